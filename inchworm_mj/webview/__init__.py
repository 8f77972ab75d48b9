"""``view --web``: the simulation served live (or a finished run replayed) through MuJoCo Studio's web viewer.

The host steps the project's own :class:`inchworm_mj.core.sim.Simulation` (its MuJoCo engine plugins every step,
the drive every 50 ms) with no display; the browser draws the scene in WebGL. Modules, one job each:

- :mod:`.series`: the run's samples keyed by drive time (what the panel plots and shows while scrubbing);
- :mod:`.heater`: the drive the panel switches on and off, validated like the command line's;
- :mod:`.live`, :mod:`.replay`: what is shown: a live :class:`~inchworm_mj.core.sim.Simulation` or a replayed
  ``trajectory.csv``;
- :mod:`.pose`: the robot's pose from a trajectory row (for the replay);
- :mod:`.events`: the messages between the simulation thread and the viewer thread;
- :mod:`.stepper`: the Studio simulation plugin that steps the run (pause, step, speed, reset);
- :mod:`.panel`: the Studio viewer plugin: live plots, readouts and the drive controls;
- :mod:`.server`: the command: binding, the viewer thread, the loop, Ctrl-C and SIGTERM.
"""
