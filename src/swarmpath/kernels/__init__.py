"""Compiled kernels (numba, cached on disk): each module holds one idea.

Nothing here decides anything new: every kernel computes exactly what a plain
numpy function elsewhere in swarmpath computes, and a test says so. Kernels
depend on nothing above the cell conventions of :mod:`swarmpath.cells`.

The swarm step and what it runs on:

* :mod:`.rng`: numpy's PCG64 stepped inline, with jump-ahead;
* :mod:`.sync`: atomics, a spin barrier, bit tricks for threads inside a kernel;
* :mod:`.rows`: row-parallel passes over big grids on a small thread pool;
* :mod:`.grids`: padded masks and legal move bits;
* :mod:`.fields`: the ``ring`` and ``geodesic`` power in one pass;
* :mod:`.search`: bucket-queue Dijkstra (octile and weighted), path walk-back;
* :mod:`.swarm_state`: the step's named state (arrays, scalars) and every encoding;
* :mod:`.swarm_draws`: the step's random draws, for PCG64 or pre-drawn numbers;
* :mod:`.swarm_decide`: a robot's velocity and move, the leader's move, the next leader;
* :mod:`.swarm_claim`: claims on cells: staking, resolving, moving, waking waiters;
* :mod:`.swarm_step`: the swarm step, one kernel for one thread and one for several,
  both built from the helpers above.

The other planners:

* :mod:`.astar`: A* with a binary heap;
* :mod:`.descent`: a robot descending a potential (the classic potential field);
* :mod:`.aco_state`, :mod:`.aco_tours`, :mod:`.aco`: the ant colony;
* :mod:`.path_moves`, :mod:`.ga`, :mod:`.sa`: path operators, the genetic algorithm, annealing;
* :mod:`.paths`: loop removal and shortcutting of a found path.

Local planning:

* :mod:`.sensing`: the cells a sensor sees; :mod:`.belief`: the shared map's update;
* :mod:`.repair`: repairing the goal distance and the fields as cells change;
* :mod:`.movers`: one step of the moving obstacles;
* :mod:`.dstar_lite`: D* Lite, the one-robot baseline.

The environment: :mod:`.env_moves` (every robot's requested move at once),
:mod:`.env_windows` (egocentric windows). Any dimension: :mod:`.bucket_search` (the bucket Dijkstra of volumes' distances and paths); 3D: the volume parts of :mod:`.astar`, :mod:`.fields`; the swarm step of any dimension, 2D and 3D: :mod:`.table_swarm`.
"""
