"""Independent references that only tests and benchmarks use: the continuous elastica
(`elastica`), the paper's tension redistribution (`redistribution`) and the batched solver's
march in plain NumPy (`batch_march`)."""
