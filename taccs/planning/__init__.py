"""Planning: from a problem (a start, a task pose, obstacles, limits) to a certified two-arm motion.

Read in this order (each module holds one idea):

* :mod:`~taccs.planning.workspace`: the problem with its robot and collision models, built once and passed
  to everything below.
* :mod:`~taccs.planning.objectives` (Eqs. 8, 11-13, Table 4's F) and :mod:`~taccs.planning.timing` (the
  best motion times in closed form for a target configuration).
* :mod:`~taccs.planning.branches`: both arms' IK for a batch of frame-2 poses, all 64 branch pairs at once,
  and their objective; :mod:`~taccs.planning.sampled_clearance`: cheap clearance screens of the straight
  motions to many targets.
* :mod:`~taccs.planning.screening`: the screen that picks the starts of the refinements.
* :mod:`~taccs.planning.joint_space` and :mod:`~taccs.planning.refine`: the local refinement of one target
  in joint space (SLSQP with the FK equality and Coal's exact clearance).
* :mod:`~taccs.planning.certification`: the clearance certificate of a motion (true shapes, every instant).
* :mod:`~taccs.planning.certified` (the best certified target from a list of starts) and
  :mod:`~taccs.planning.basins` (wider screens, the pair sweep and hops where the clearance costs
  something): the search every method's refinement runs.
* The methods: :mod:`~taccs.planning.direct` (the default, the F optimum), :mod:`~taccs.planning.single`
  (Algorithm A1), :mod:`~taccs.planning.bilayer` (Algorithm A2), :mod:`~taccs.planning.viapoints` (motions
  through via-points); :mod:`~taccs.planning.pso` is the paper methods' swarm.
* :mod:`~taccs.planning.prechecks`: impossible tasks refused before any search, with the reason.
* :mod:`~taccs.planning.finalize`, :mod:`~taccs.planning.result` (the :class:`~taccs.planning.result.Plan`
  and its JSON), :mod:`~taccs.planning.plan_document` and :mod:`~taccs.planning.verify` (a plan file read
  back and checked); :mod:`~taccs.planning.api`: ``taccs.plan``.
* :mod:`~taccs.planning.feasible_space`: the feasible-space analysis of frame 2 (Section 5).
"""
