"""Independent references that only tests and benchmarks use: the continuous elastica
(`elastica`) and the paper's tension redistribution (`redistribution`)."""
