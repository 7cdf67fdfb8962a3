"""Driving the prototype: the serial protocol, the controller logic, the driver and the emulator.

- :mod:`~cr_design.hardware.protocol`: pure frame encoding and decoding (docs/protocol.md).
- :mod:`~cr_design.hardware.controller`: the controller's logic in Python, a mirror of the C
  firmware (firmware/src); :mod:`~cr_design.hardware.firmware` loads the C code itself.
- :mod:`~cr_design.hardware.driver`: ``Controller``, the pyserial context manager.
- :mod:`~cr_design.hardware.emulator`: ``Emulator``, the controller on a pseudo-terminal, with
  motor dynamics and fault injection.
- :mod:`~cr_design.hardware.pulley`, :mod:`~cr_design.hardware.limits`,
  :mod:`~cr_design.hardware.motion`: mm <-> counts (the pulley's calibration), soft limits, one
  logged motion.
- :mod:`~cr_design.hardware.procedures`: what ``cr-design hw`` does with them (calibrate the
  pulley, go home, plan a winding).
- :mod:`~cr_design.hardware.synthetic_prototype` and :mod:`~cr_design.hardware.camera`: truth
  mode, a robot that is not our model (hidden friction, rigid discs, build tolerances) and its
  photos; the sim-to-real study builds such prototypes too.

pyserial is imported only when a port opens.
"""
