#!/usr/bin/env python3
"""Reference scenario cases for camrl's `scenario` tests, from CrowdNav's own generator.

This is a faithful transcription of CrowdNav's test-case generator
(github.com/vita-epfl/CrowdNav, commit 20d6780, `crowd_sim/envs/crowd_sim.py`:
`reset`, `generate_random_human_position`, `generate_circle_crossing_human`,
`generate_square_crossing_human`; `crowd_sim/envs/utils/agent.py`: `sample_random_attributes`)
running on numpy's legacy global generator, exactly as CrowdNav does:

1. `reset(phase='test')` places the robot at (0, -circle_radius) with goal (0, +circle_radius)
   and calls `np.random.seed(1000 + case)` (test cases start after the 1000 validation seeds);
2. humans are generated one at a time, each checked against `[robot] + humans so far`;
3. circle crossing: loop { angle = random()*2pi; px_noise = (random()-0.5)*v_pref;
   py_noise = (random()-0.5)*v_pref; p = R(cos, sin) + noise } until p is at least
   `r_h + r_a + discomfort_dist` from every earlier agent's position AND goal; goal = -p;
4. square crossing: sign = -1 if random() > 0.5 else 1; loop { px = random()*W/2*sign;
   py = (random()-0.5)*W } until clear of every earlier agent's *position*; then loop
   { gx = random()*W/2*(-sign); gy = (random()-0.5)*W } until clear of every earlier
   agent's *goal*.

The `crowdnav` preset is CrowdNav's `env.config` (circle radius 4, square width 10, human and
robot radius 0.3, v_pref 1, discomfort_dist 0.2, randomize_attributes false).

The `paper` preset is camrl's extension, NOT CrowdNav: the same procedure with circle radius 8,
square width 16, and each human's v_pref drawn as `np.random.uniform(0.5, 3.0)` first, before
its position (where CrowdNav's `sample_random_attributes` would draw). The radius stays fixed.

Usage: .venv/bin/python scripts/gen_crowdnav_cases.py [out_dir] [--check-upstream CROWD_SIM_PY]
Writes `<preset>_<scenario>_<n>.json` for scenario in {circle, square}, n in {5, 10},
20 test cases (seeds 1000..1019) each.

`--check-upstream` additionally runs CrowdNav's own, unmodified `crowd_sim/envs/crowd_sim.py`
(with gym, rvo2, matplotlib and the Agent class stubbed out) on the crowdnav preset and fails
unless every case it generates is bit-identical to this transcription's.
"""

import json
import os
import sys

import numpy as np

PRESETS = {
    "crowdnav": dict(circle_radius=4.0, square_width=10.0, human_radius=0.3, robot_radius=0.3,
                     discomfort_dist=0.2, v_pref=1.0, v_pref_range=None),
    "paper": dict(circle_radius=8.0, square_width=16.0, human_radius=0.3, robot_radius=0.3,
                  discomfort_dist=0.2, v_pref=None, v_pref_range=(0.5, 3.0)),
}
N_CASES = 20
FIRST_SEED = 1000  # CrowdNav: counter_offset['test'] = case_capacity['val'] = 1000


class Agent:
    """The fields of CrowdNav's `Agent` that the generator reads."""

    def __init__(self, radius, v_pref):
        self.radius = radius
        self.v_pref = v_pref
        self.px = self.py = self.gx = self.gy = None

    def set(self, px, py, gx, gy):
        self.px, self.py, self.gx, self.gy = px, py, gx, gy


def new_human(cfg):
    human = Agent(cfg["human_radius"], cfg["v_pref"])
    if cfg["v_pref_range"] is not None:
        # camrl paper preset: v_pref drawn before the position (CrowdNav's
        # sample_random_attributes slot); the radius is not drawn.
        low, high = cfg["v_pref_range"]
        human.v_pref = np.random.uniform(low, high)
    return human


def generate_circle_crossing_human(cfg, robot, humans):
    human = new_human(cfg)
    while True:
        angle = np.random.random() * np.pi * 2
        px_noise = (np.random.random() - 0.5) * human.v_pref
        py_noise = (np.random.random() - 0.5) * human.v_pref
        px = cfg["circle_radius"] * np.cos(angle) + px_noise
        py = cfg["circle_radius"] * np.sin(angle) + py_noise
        collide = False
        for agent in [robot] + humans:
            min_dist = human.radius + agent.radius + cfg["discomfort_dist"]
            if np.linalg.norm((px - agent.px, py - agent.py)) < min_dist or \
                    np.linalg.norm((px - agent.gx, py - agent.gy)) < min_dist:
                collide = True
                break
        if not collide:
            break
    human.set(px, py, -px, -py)
    return human


def generate_square_crossing_human(cfg, robot, humans):
    human = new_human(cfg)
    width = cfg["square_width"]
    if np.random.random() > 0.5:
        sign = -1
    else:
        sign = 1
    while True:
        px = np.random.random() * width * 0.5 * sign
        py = (np.random.random() - 0.5) * width
        collide = False
        for agent in [robot] + humans:
            if np.linalg.norm((px - agent.px, py - agent.py)) < \
                    human.radius + agent.radius + cfg["discomfort_dist"]:
                collide = True
                break
        if not collide:
            break
    while True:
        gx = np.random.random() * width * 0.5 * -sign
        gy = (np.random.random() - 0.5) * width
        collide = False
        for agent in [robot] + humans:
            if np.linalg.norm((gx - agent.gx, gy - agent.gy)) < \
                    human.radius + agent.radius + cfg["discomfort_dist"]:
                collide = True
                break
        if not collide:
            break
    human.set(px, py, gx, gy)
    return human


def generate_case(cfg, scenario, n_humans, seed):
    robot = Agent(cfg["robot_radius"], 1.0)
    robot.set(0.0, -cfg["circle_radius"], 0.0, cfg["circle_radius"])
    np.random.seed(seed)
    humans = []
    for _ in range(n_humans):
        if scenario == "circle":
            humans.append(generate_circle_crossing_human(cfg, robot, humans))
        else:
            humans.append(generate_square_crossing_human(cfg, robot, humans))
    return {
        "seed": seed,
        "robot": {"px": robot.px, "py": robot.py, "gx": robot.gx, "gy": robot.gy},
        "humans": [
            {"px": float(h.px), "py": float(h.py), "gx": float(h.gx), "gy": float(h.gy),
             "v_pref": float(h.v_pref), "radius": float(h.radius)}
            for h in humans
        ],
    }


def check_upstream(crowd_sim_py, out_dir):
    """Runs CrowdNav's own `CrowdSim.reset` and compares with the JSON just written."""
    import configparser
    import types
    for name in ["gym", "rvo2", "matplotlib", "matplotlib.lines", "crowd_sim", "crowd_sim.envs",
                 "crowd_sim.envs.utils", "crowd_sim.envs.utils.info", "crowd_sim.envs.utils.utils",
                 "crowd_sim.envs.utils.human"]:
        sys.modules.setdefault(name, types.ModuleType(name))
    sys.modules["gym"].Env = object
    sys.modules["matplotlib"].patches = None
    sys.modules["crowd_sim.envs.utils.utils"].point_to_segment_dist = None

    class StubPolicy:
        multiagent_training = True
        time_step = None

    class StubAgent(Agent):
        # The parts of CrowdNav's Agent that `reset` touches (agent.py, same commit).
        def __init__(self, config, section):
            super().__init__(config.getfloat(section, "radius"), config.getfloat(section, "v_pref"))
            self.visible = config.getboolean(section, "visible")
            self.policy = StubPolicy()
            self.sensor = config.get(section, "sensor")

        def set(self, px, py, gx, gy, vx=0, vy=0, theta=0, radius=None, v_pref=None):
            super().set(px, py, gx, gy)

        def get_observable_state(self):
            return None

    sys.modules["crowd_sim.envs.utils.human"].Human = StubAgent
    namespace = {}
    with open(crowd_sim_py) as f:
        exec(compile(f.read(), crowd_sim_py, "exec"), namespace)
    cfg = PRESETS["crowdnav"]
    mismatches = 0
    for scenario in ("circle", "square"):
        for n_humans in (5, 10):
            config = configparser.RawConfigParser()
            config.read_dict({
                "env": {"time_limit": "25", "time_step": "0.25", "val_size": "100",
                        "test_size": "500", "randomize_attributes": "false"},
                "reward": {"success_reward": "1", "collision_penalty": "-0.25",
                           "discomfort_dist": str(cfg["discomfort_dist"]),
                           "discomfort_penalty_factor": "0.5"},
                "sim": {"train_val_sim": scenario + "_crossing", "test_sim": scenario + "_crossing",
                        "square_width": str(cfg["square_width"]),
                        "circle_radius": str(cfg["circle_radius"]), "human_num": str(n_humans)},
                "humans": {"visible": "true", "policy": "orca", "radius": str(cfg["human_radius"]),
                           "v_pref": str(cfg["v_pref"]), "sensor": "coordinates"},
                "robot": {"visible": "false", "policy": "none", "radius": str(cfg["robot_radius"]),
                          "v_pref": "1", "sensor": "coordinates"},
            })
            env = namespace["CrowdSim"]()
            env.configure(config)
            env.set_robot(StubAgent(config, "robot"))
            with open(os.path.join(out_dir, f"crowdnav_{scenario}_{n_humans}.json")) as f:
                ours = json.load(f)["cases"]
            for i, case in enumerate(ours):
                env.reset("test", test_case=i)
                for h, r in zip(env.humans, case["humans"]):
                    if (h.px, h.py, h.gx, h.gy) != (r["px"], r["py"], r["gx"], r["gy"]):
                        mismatches += 1
    print(f"upstream check: {mismatches} mismatching humans")
    if mismatches:
        sys.exit(1)


def main():
    args = sys.argv[1:]
    upstream = None
    if "--check-upstream" in args:
        k = args.index("--check-upstream")
        upstream = args[k + 1]
        del args[k:k + 2]
    sys.argv = sys.argv[:1] + args
    out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "crowdnav_cases")
    os.makedirs(out_dir, exist_ok=True)
    for preset, cfg in PRESETS.items():
        for scenario in ("circle", "square"):
            for n_humans in (5, 10):
                doc = {
                    "generator": "scripts/gen_crowdnav_cases.py (CrowdNav 20d6780 transcription)",
                    "numpy": np.__version__,
                    "preset": preset,
                    "scenario": scenario,
                    "n_humans": n_humans,
                    "config": {k: v for k, v in cfg.items()},
                    "cases": [generate_case(cfg, scenario, n_humans, FIRST_SEED + i)
                              for i in range(N_CASES)],
                }
                path = os.path.join(out_dir, f"{preset}_{scenario}_{n_humans}.json")
                with open(path, "w") as f:
                    json.dump(doc, f, indent=1)
                    f.write("\n")
                print(path)
    if upstream is not None:
        check_upstream(upstream, out_dir)


if __name__ == "__main__":
    main()
