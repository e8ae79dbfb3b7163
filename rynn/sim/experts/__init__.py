"""Scripted experts: a closed-loop skill sequence planned from the task's goal predicates.

`make_expert(env)` works for every task of every suite; no task-specific code: each goal predicate maps to a
skill (On/In -> pick-and-place or push, Open/Close -> drawer, TurnOn -> knob), run in the goal's order.
The experts are deterministic and read the simulator state through `env.unwrapped.world`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from rynn.sim.assets import OBJECT_KINDS
from rynn.sim.experts.control import OPEN, Target, action_towards
from rynn.sim.experts.articulated import close_drawer, open_drawer, turn_knob
from rynn.sim.experts.machine import Skill
from rynn.sim.experts.pick_place import pick_place, push
from rynn.sim.predicates import holds
from rynn.sim.spec import Predicate
from rynn.sim.world import World, quat_yaw

MAX_ATTEMPTS = 3  # a skill whose predicate still fails after it ran is retried this many times in all


def skill_for(world: World, p: Predicate, corrective: bool = False) -> Skill:
    """The skill that makes predicate `p` true (`corrective`: pick_place's DAgger-label approach)."""
    if p.name == "On":
        obj, dest = p.args
        if OBJECT_KINDS[world.task.entity(dest).kind].name == "mat" and not OBJECT_KINDS[world.task.entity(obj).kind].yaw_period:
            return push(world, obj, dest)
        return pick_place(world, obj, dest, "on", corrective)
    if p.name == "In":
        return pick_place(world, *p.args, "in", corrective)
    if p.name == "Open":
        return open_drawer(world, *p.args)
    if p.name == "Close":
        return close_drawer(world, *p.args)
    return turn_knob(world, *p.args)


class ScriptedExpert:
    """Runs one skill per goal predicate, in order, retrying a skill whose predicate does not hold."""

    def __init__(self, env: gym.Env, corrective: bool = False):
        self.env, self.corrective = env.unwrapped, corrective
        self.reset()

    def reset(self) -> None:
        self.goal_index, self.attempts, self.skill = 0, 0, None

    def select_action(self, obs: Any = None) -> np.ndarray:
        world: World = self.env.world
        goal = world.task.goal
        while self.goal_index < len(goal):
            if self.skill is None:
                if holds(world, goal[self.goal_index]) or self.attempts >= MAX_ATTEMPTS:
                    self.goal_index, self.attempts = self.goal_index + 1, 0
                    continue
                self.skill = skill_for(world, goal[self.goal_index], self.corrective)
                self.attempts += 1
            action = self.skill.step(world)
            if action is not None:
                return action.astype(np.float32)
            self.skill = None
        # Everything done: rise slowly with the fingers open while the last object settles.
        up = Target(world.eef_pos + np.array([0.0, 0.0, 0.02]), quat_yaw(world.eef_quat), OPEN)
        return action_towards(world, up).astype(np.float32)


def make_expert(env: gym.Env, corrective: bool = False) -> ScriptedExpert:
    """The scripted expert of `env`'s task; `corrective` labels a DAgger recording (pick_place's docstring)."""
    return ScriptedExpert(env, corrective)
