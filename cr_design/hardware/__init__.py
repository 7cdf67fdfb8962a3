"""Driving the prototype: the serial protocol, the controller logic, the driver and the emulator.

A controller drives K motors (1..4), one channel each, with limits per motor; a design of K
motors winds motor k on channel k (`motion.move_windings`, ``hw wind``).

- [`protocol`][cr_design.hardware.protocol]: pure frame encoding and decoding (docs/protocol.md).
- `controller`: the controller's logic in Python, a mirror of the C
  firmware (firmware/src); `firmware` loads the C code itself.
- [`driver`][cr_design.hardware.driver]: ``Controller``, the pyserial context manager.
- [`emulator`][cr_design.hardware.emulator]: ``Emulator``, the controller on a pseudo-terminal, with
  motor dynamics and fault injection.
- [`pulley`][cr_design.hardware.pulley], [`limits`][cr_design.hardware.limits],
  [`motion`][cr_design.hardware.motion]: mm <-> counts (the pulley's calibration), soft limits, one
  logged motion.
- `procedures`: what ``cr-design hw`` does with them (calibrate the
  pulley, go home, plan a winding).
- `synthetic_prototype` and `camera`: truth
  mode, a robot that is not our model (hidden friction, rigid discs, build tolerances) and its
  photos; the sim-to-real study builds such prototypes too.

pyserial is imported only when a port opens.
"""
