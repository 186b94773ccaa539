"""The benchmarks of the documentation's benchmarks page, installed with the package.

* :mod:`armangle.bench.run`: the paper's claim, the arm-angle method against the full
  7-joint IPOPT problem (``armangle bench``).
* :mod:`armangle.bench.kinematics`, :mod:`armangle.bench.dynamics`: speed of the
  kinematic core and of the free-floating model.
* :mod:`armangle.bench.paper_disturbance`: |delta_q| over the paper's feasible set.
* :mod:`armangle.bench.peers`: against other IK solvers, analytic and iterative, on the
  iiwa14 preset, one table per pose set (needs ``armangle[peers]``): the solvers are in
  :mod:`armangle.bench.analytic_peers` and :mod:`armangle.bench.numeric_peers`, the
  latter on the URDF that :mod:`armangle.bench.dh_urdf` writes from the preset; the rows
  and checks in :mod:`armangle.bench.peer_rows`.

Each module has a ``main(argv, default_out)``; results go to ``--out``, by default
benchmarks/results/ of a source checkout, else ./armangle-bench/
(:func:`armangle.bench.common.results_dir`). The scripts in the checkout's
benchmarks/ call these.
"""
