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

Usage: .venv/bin/python scripts/gen_crowdnav_cases.py [out_dir]
Writes `<preset>_<scenario>_<n>.json` for scenario in {circle, square}, n in {5, 10},
20 test cases (seeds 1000..1019) each.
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


def main():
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


if __name__ == "__main__":
    main()
