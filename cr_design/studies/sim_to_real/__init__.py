"""Sim-to-real: the nine targets on a synthetic prototype that is not our model (beyond the paper).

The prototype (`cr_design.hardware.synthetic_prototype`) has a hidden tendon friction mu_true
(one for all robots: the same tendon and discs), rigid discs, build tolerances (d_n +- 0.3 mm,
R +- 0.2 mm, E +- 10 %), camera noise and, unless switched off (``structural=False``), the truth's
structural differences that no parameter of our model absorbs (`STRUCTURAL`: friction per guide
hole +-30 % around mu_true, an elastic tendon, disc clearance on the rod); it is measured only
through rendered photos and marker detection, as a real one would be. The study:

1. measures the certified frictionless optima (``data/grid_optima.json``) on their prototypes: E
   against the target from one photo each, wound up from the straight rod;
2. calibrates mu from five photos of one calibration design (the circle; M = 9; windings 0.5, 0.8,
   1.0, 0.8, 0.5 of its own, so both directions and a reversal), with ``cr-design calibrate``'s fit
   (`cr_design.calibration.fit`; the build's rigid discs and its stated tolerances are known
   facts the fit uses, the interval includes the tolerances; the records replayed in order); the
   calibration is written to ``sim_to_real_calibration.json``;
3. re-designs every target with the calibrated model (rigid discs): the robot already built is
   re-wound, and where a re-optimization is run (``reoptimize``: d_n, j and w anew by the GA under
   the calibrated mu, the build's discs, one seed) its design replaces the built one if it
   simulates better (it is then built as a new prototype with its own tolerances). The winding
   and the way to reach it are chosen on the study's grid
   (`rewind`): wound up from the straight rod (the
   wind branch), or wound past it and released to it (the tendon sticks, then slides back: the
   release branch pulls the tip harder than the base, which the targets that curl toward the tip
   need), scored by the worst E over the calibrated mu and the ends of its
   95 % interval (a path that fails at one of them, e.g. past the reach, is out);
4. measures the friction-aware designs on their prototypes, reached the same way;
5. the robust stage (`robust`): a design for the robots as built (mu on the calibration's interval,
   the build's tolerances), its simulated median and P95 of E over robots as built, each re-wound
   within +-10 mm of its winding, and its prototype re-wound the same way on the bench (a photo
   at each winding, the best one photographed afresh).

Goals of the friction-aware design loop: mu within +-0.02 of mu_true; each friction-aware design
measures within 1.5 x its simulated E and at most half of the frictionless design's measured E.
Goals of the robust stage: each robust design measures within 1.25 x its simulated median and at
most half of the frictionless design's measured E.
Quick mode runs the circle only, with coarser sweeps (the winding grid around its own winding in
2 mm steps, the calibration's and the hysteresis loop's replay in 4 mm steps) and 16 robots
instead of 64.

The modules: `measurement` (what is done to a prototype:
photos, E, the bench re-winding, the calibration, the hysteresis loop), `rewind`
(the winding search), `robust` (the robust stage), `study` (the orchestration, ``run``) and
`output` (its tables, figures and summary).
"""

from __future__ import annotations

from cr_design.studies.sim_to_real.study import run, run_targets

__all__ = ["run", "run_targets"]
