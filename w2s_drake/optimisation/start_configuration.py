"""Where to start (shared/paper/ §2.3): the start configuration that maximises the
affordance model's score, as one Drake MathematicalProgram.

Variables: the 7 arm joint angles of each of ``starts`` copies (the fingers held
open), solved together, so every cost evaluation is one batched torch call. Cost:
minus the sum of the copies' logits, with value and gradient from torch (a Python
cost on Drake's AutoDiffXd: the gradient in q is autograd's, chained into Drake's
derivatives). Constraints, Drake's own: ``MinimumDistanceLowerBoundConstraint``
(every robot-environment pair at least ``margin_m`` apart), ``GazeTargetConstraint``
(the target's centre within ``gaze_cone_rad`` of the wrist camera's optical axis),
joint limits. SNOPT solves it, within ``max_iterations`` major iterations (chosen on
validation scenes: docs/pipeline.md); a copy that does not end feasible, or ends
lower than it began, keeps its initial start where that satisfies the constraints
(so the result is never worse than the sampler's starts), and only where no copy
is then feasible does IPOPT run from the same initial guess. Each copy starts at
one of the sampler's starts (in distribution for the model, as the seed does); the
result keeps the best copy by score among those that satisfy the constraints at
the solution and whose camera sees the target in the rendered label image
(occlusion included).

The geometry the constraints see is the scene's (the privileged meshes, as the
seed's simulation did); the caller may pass a scene built from what the robot
perceived instead.
"""

import dataclasses as dc
import time

import numpy as np
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue
from pydrake.multibody.inverse_kinematics import (
    GazeTargetConstraint,
    MinimumDistanceLowerBoundConstraint,
)
from pydrake.solvers import (
    IpoptSolver,
    MathematicalProgram,
    SnoptSolver,
    SolverOptions,
)

from w2s_drake.affordance.affordance_model import AffordanceModel, probability
from w2s_drake.affordance.network import SceneEncoding
from w2s_drake.planning.collision_checker import MakePlanningDiagram
from w2s_drake.robot import panda
from w2s_drake.skills.kinematic_view import KinematicView, without_held_object


@dc.dataclass
class StartOptimiserConfig:
    """Constraints and solver settings of the start optimisation."""

    # Least robot-environment distance, m (the start sampler's margin).
    margin_m: float = 0.02
    # The target's centre within this angle of the camera's optical axis, rad.
    gaze_cone_rad: float = 0.35
    # Joint-limit margin, rad.
    limit_margin_rad: float = 0.1
    # Major iterations allowed (SNOPT) / iterations (IPOPT).
    max_iterations: int = 15
    # Feasibility tolerance of the constraints at the solution.
    tolerance: float = 1e-3
    # SNOPT's "Major step limit": a line search starts at most this far, relative to
    # max(1, |q|), rad (SNOPT's default 2.0: a first step of radians in joint space,
    # often into collision, then iterations spent regaining feasibility).
    major_step_limit: float = 2.0

    def __post_init__(self):
        if not self.margin_m >= 0 or not 0 < self.gaze_cone_rad < np.pi / 2:
            raise ValueError("StartOptimiserConfig: margin_m >= 0, gaze in (0, pi/2)")
        if self.max_iterations < 1:
            raise ValueError("StartOptimiserConfig.max_iterations: must be >= 1")
        if not self.major_step_limit > 0:
            raise ValueError(
                "StartOptimiserConfig.major_step_limit: must be > 0, got "
                f"{self.major_step_limit}"
            )


@dc.dataclass
class StartResult:
    """The chosen start and how each copy fared."""

    success: bool
    # The chosen start (None without one) and its score (probability) and logit.
    q: np.ndarray | None
    score: float
    logit: float
    # Per copy: q0, q, logit, score, feasible, target_pixels, view_angle_rad, kept
    # ("solution", or "q0": the solution was infeasible or lower, the start kept).
    starts: list[dict]
    # Solver(s) used and their status, cost evaluations (torch calls), wall time
    # and this process's CPU time (on a loaded machine the CPU time is the figure
    # to compare).
    solver: str
    status: str
    cost_evaluations: int
    time_s: float
    reason: str = ""
    cpu_s: float = float("nan")

    def to_json(self) -> dict:
        out = dc.asdict(self)
        out["q"] = None if self.q is None else self.q.tolist()
        out["starts"] = [
            {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in s.items()}
            for s in self.starts
        ]
        return out


class StartProblem:
    """The program for one scene: built once, solvable from any initial starts."""

    def __init__(
        self,
        *,
        view: KinematicView,
        model: AffordanceModel,
        encoding: SceneEncoding,
        starts: int = 3,
        config: StartOptimiserConfig | None = None,
    ):
        self.view, self.model, self.encoding = view, model, encoding
        self.config = config or StartOptimiserConfig()
        c = self.config
        # A place view's held object rides in the hand (robot geometry here too).
        if view.held is None:
            diagram, robot = MakePlanningDiagram(scene=without_held_object(view.scene))
        else:
            diagram, robot = MakePlanningDiagram(scene=view.scene, attached=view.held)
        finger = panda.FINGER_MAX if view.held is None else view.held.width / 2
        self._diagram = diagram
        plant = diagram.plant()
        self._context = diagram.CreateDefaultContext()
        plant_context = plant.GetMyMutableContextFromRoot(self._context)
        arm = panda.arm_joint_indices(plant, robot.instance)
        fingers = [
            plant.GetJointByName(n, robot.instance).position_start()
            for n in panda.FINGER_JOINTS
        ]
        self.prog = prog = MathematicalProgram()
        self.q_vars = []
        distance = MinimumDistanceLowerBoundConstraint(plant, c.margin_m, plant_context)
        camera = plant.GetFrameByName(robot.camera_frame, robot.instance)
        gaze = GazeTargetConstraint(
            plant,
            camera,
            np.zeros(3),
            np.array([0.0, 0.0, 1.0]),
            plant.world_frame(),
            view.p_WT,
            c.gaze_cone_rad,
            plant_context,
        )
        for k in range(starts):
            full = prog.NewContinuousVariables(plant.num_positions(), f"q{k}")
            prog.AddBoundingBoxConstraint(
                panda.Q_LOWER + c.limit_margin_rad,
                panda.Q_UPPER - c.limit_margin_rad,
                full[arm],
            )
            prog.AddBoundingBoxConstraint(finger, finger, full[fingers])
            prog.AddConstraint(distance, full)
            prog.AddConstraint(gaze, full)
            self.q_vars.append((full, arm))
        arm_vars = np.concatenate([full[a] for full, a in self.q_vars])
        prog.AddCost(self._cost, vars=arm_vars)
        self.evaluations = 0

    def _cost(self, x):
        """Minus the copies' summed logit: one batched torch call."""
        self.evaluations += 1
        n = len(self.q_vars)
        if x.dtype != object:
            return -float(self.model.logits(self.encoding, x.reshape(n, 7)).sum())
        values = ExtractValue(x).reshape(n, 7)
        logits, grads = self.model.logits_and_gradients(self.encoding, values)
        dx = ExtractGradient(x)
        return AutoDiffXd(-float(logits.sum()), -grads.reshape(-1) @ dx)

    def solve(self, initial: list[np.ndarray]) -> StartResult:
        """Solves from the given starts (one per copy, 7 joint angles each)."""
        t0, cpu0 = time.perf_counter(), time.process_time()
        if len(initial) != len(self.q_vars):
            raise ValueError(
                f"need {len(self.q_vars)} initial starts, got {len(initial)}"
            )
        self.evaluations = 0
        guess = np.zeros(self.prog.num_vars())
        for (full, arm), q0 in zip(self.q_vars, initial, strict=True):
            values = np.full(len(full), panda.FINGER_MAX)
            values[arm] = q0
            for var, value in zip(full, values, strict=True):
                guess[self.prog.FindDecisionVariableIndex(var)] = value
        options = SolverOptions()
        snopt, ipopt = SnoptSolver(), IpoptSolver()
        options.SetOption(
            snopt.solver_id(), "Major iterations limit", self.config.max_iterations
        )
        options.SetOption(
            snopt.solver_id(), "Major step limit", self.config.major_step_limit
        )
        options.SetOption(ipopt.solver_id(), "max_iter", self.config.max_iterations)
        solver_name = "snopt"
        result = snopt.Solve(self.prog, guess, options)
        starts = self._copies(initial, result)
        # One batched call for the initial starts' logits (this is the cost's path).
        q0_logits = self.model.logits(self.encoding, np.stack(initial))
        starts = [
            self._better_of(s, float(l0))
            for s, l0 in zip(starts, q0_logits, strict=True)
        ]
        if not any(s["feasible"] for s in starts):
            # SNOPT ended without a usable start: IPOPT from the same guess.
            solver_name = f"snopt ({result.get_solution_result().name}), then ipopt"
            result = ipopt.Solve(self.prog, guess, options)
            starts = self._copies(initial, result)
        status = result.get_solution_result().name
        times = time.perf_counter() - t0, time.process_time() - cpu0
        return self._choose(starts, solver_name, status, *times)

    def _better_of(self, copy: dict, q0_logit: float) -> dict:
        """The copy's solution, or its initial start (logit ``q0_logit``) where the
        solution is not feasible (e.g. at the iteration limit) or scores lower and
        the start is feasible: the optimisation never does worse than the sampler's
        starts."""
        if copy["feasible"] and copy["logit"] >= q0_logit:
            return copy
        initial = {**self._judge(copy["q0"], copy["q0"], q0_logit), "kept": "q0"}
        return initial if initial["feasible"] else copy

    def _copies(self, initial, result) -> list[dict]:
        solutions = [result.GetSolution(full)[arm] for full, arm in self.q_vars]
        # The copies' logits in one batched call (each call costs ~8 ms, mostly
        # per-operation overhead, whatever the batch).
        logits = self.model.logits(self.encoding, np.stack(solutions))
        return [
            {**self._judge(q0, q, float(logit)), "kept": "solution"}
            for q0, q, logit in zip(initial, solutions, logits, strict=True)
        ]

    def _judge(self, q0, q, logit: float) -> dict:
        """A copy's solution q with logit ``logit``: its score and whether it
        satisfies the constraints (checked again here, with the camera's rendered
        view of the target)."""
        in_limits = bool(
            np.all(q >= panda.Q_LOWER + self.config.limit_margin_rad - 1e-6)
            and np.all(q <= panda.Q_UPPER - self.config.limit_margin_rad + 1e-6)
        )
        clear = self.view.collision_free(q) if in_limits else False
        _, angle = self.view.view_of_target(q)
        pixels = self.view.target_pixels(q)
        feasible = (
            in_limits
            and clear
            and angle <= self.config.gaze_cone_rad + self.config.tolerance
            and pixels > 0
        )
        return {
            "q0": np.asarray(q0, float),
            "q": q,
            "logit": logit,
            "score": float(probability(logit)),
            "feasible": bool(feasible),
            "target_pixels": int(pixels),
            "view_angle_rad": angle,
        }

    def _choose(self, starts, solver, status, time_s, cpu_s) -> StartResult:
        feasible = [s for s in starts if s["feasible"]]
        common = dict(
            starts=starts,
            solver=solver,
            status=status,
            cost_evaluations=self.evaluations,
            time_s=time_s,
            cpu_s=cpu_s,
        )
        if not feasible:
            return StartResult(
                success=False,
                q=None,
                score=0.0,
                logit=-np.inf,
                reason="no start satisfies the constraints (collision margin, gaze, "
                f"target visible) after {solver} ({status})",
                **common,
            )
        best = max(feasible, key=lambda s: s["logit"])
        return StartResult(
            success=True,
            q=best["q"],
            score=best["score"],
            logit=best["logit"],
            **common,
        )


def best_starts(
    model: AffordanceModel, encoding: SceneEncoding, candidates: np.ndarray, n: int
) -> list[np.ndarray]:
    """The ``n`` candidates (K, 7) with the highest logits for the scene, best first,
    scored in one batched call (no gradient): initial guesses nearer a good optimum
    than the sampler's first draws."""
    candidates = np.asarray(candidates, float)
    if candidates.ndim != 2 or candidates.shape[1] != 7 or len(candidates) < 1:
        raise ValueError(f"candidates: need (K >= 1, 7), got {candidates.shape}")
    if n < 1:
        raise ValueError(f"n: must be >= 1, got {n}")
    order = np.argsort(-model.logits(encoding, candidates), kind="stable")
    return [candidates[i] for i in order[:n]]


def SolveStartConfiguration(
    *,
    view: KinematicView,
    model: AffordanceModel,
    encoding: SceneEncoding,
    initial: list[np.ndarray],
    config: StartOptimiserConfig | None = None,
) -> StartResult:
    """Maximises the affordance score over the arm's joint angles from ``initial``
    (the sampler's starts) for the scene in ``view`` whose observation ``encoding``
    the model encoded; see the module docstring."""
    problem = StartProblem(
        view=view, model=model, encoding=encoding, starts=len(initial), config=config
    )
    return problem.solve(initial)
