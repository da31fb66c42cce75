"""Load the paper's scenario, change a parameter, run both, compare metrics, plot, and use the controller."""

import numpy as np

import shoal

scenario = shoal.Scenario.load("paper")  # a built-in name, or a path to a TOML file
wider = scenario.with_changes(name="paper-r7", **{"obstacles[4].radius": 7.0})  # any dotted key
for s in (scenario, wider):
    run = shoal.simulate(s)
    m = run.metrics
    print(f"{s.name}: arrived {m['arrived']}/{m['n_agents']}, min clearance {m['min_clearance_m']:.2f} m, "
          f"last arrival {m['last_arrival_s']} s")
run.tracks_figure().savefig("paper-r7-tracks.png")

controller = shoal.Controller(scenario)  # the control law alone, for a vehicle loop
q, p = scenario.initial_state()  # (N, D) positions in m and velocities in m/s
u = controller(q, p)  # (N, D) commanded accelerations in m/s²
print("u of AUV 1 at the start:", np.round(u[0], 3), "m/s²")
