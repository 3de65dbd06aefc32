"""Benchmark: cost per tick of each estimator, in µs (target: compensation + EE solver < 100 µs).

Each estimator is evaluated as it runs in a diagram, through its LeafSystem's output port
on a fresh input (so no cached value is reused), on the TX90L model; the median over
many calls is reported.

    python -m tests.benchmarks.bench_estimators --out out/bench_estimators.json
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np

from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_joint_torques import BaseSensorJointTorqueEstimator
from basesense.systems.base_wrench_compensator import BaseWrenchCompensator
from basesense.systems.chain_sensor_estimator import ChainSensorEstimator
from basesense.systems.ee_wrench_solver import EEWrenchSolver

Q = np.array([0.3, 0.5, 0.4, 0.2, 0.6, 0.1])


def _time(system, inputs: dict, output: str, n: int) -> float:
    ctx = system.CreateDefaultContext()
    rng = np.random.default_rng(0)
    samples = []
    for _ in range(n):
        for name, value in inputs.items():
            system.GetInputPort(name).FixValue(ctx, value + 1e-6 * rng.standard_normal(value.size))
        t0 = time.perf_counter()
        system.GetOutputPort(output).Eval(ctx)
        samples.append(time.perf_counter() - t0)
    return 1e6 * float(np.median(samples))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/bench_estimators.json")
    parser.add_argument("--calls", type=int, default=2000)
    args = parser.parse_args()
    model = ArmModel("tx90l")
    x = np.concatenate([Q, 0.1 * np.ones(6)])
    a = 0.5 * np.ones(6)
    F = np.array([10.0, -20.0, 1.0, 5.0, -3.0, -1180.0])
    cases = {
        "compensator_dynamics_full": (
            BaseWrenchCompensator(model, "dynamics"),
            {"base_wrench": F, "joint_state": x, "joint_acceleration": a},
            "external_base_wrench",
        ),
        "compensator_quasi_static_reduced": (
            BaseWrenchCompensator(model, "quasi_static", reduced=True),
            {"base_wrench": F[[5, 0, 1]], "joint_state": x},
            "external_base_wrench",
        ),
        "ee_solver_min_norm": (EEWrenchSolver("min_norm"), {"h_B_red": F[[5, 0, 1]], "p_BoEo_B": np.ones(3)}, "F_E_B"),
        "ee_solver_full": (EEWrenchSolver("full"), {"base_wrench": F, "p_BoEo_B": np.ones(3)}, "F_E_B"),
        "bsc_joint_torques_dynamic": (
            BaseSensorJointTorqueEstimator(model, "dynamic"),
            {"base_wrench": F, "joint_state": x, "joint_acceleration": a},
            "joint_torque_estimate",
        ),
        "chain_sensor_link3": (
            ChainSensorEstimator(model, 3),
            {"chain_sensor_wrench": F, "joint_state": x, "joint_acceleration": a},
            "ee_wrench_estimate",
        ),
    }
    result = {name: _time(system, inputs, port, args.calls) for name, (system, inputs, port) in cases.items()}
    result["compensation_plus_solver_us"] = result["compensator_dynamics_full"] + result["ee_solver_min_norm"]
    result["target_us"] = 100.0
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps({"estimator_cost_per_tick_us": result}, indent=2))
    for name, us in result.items():
        print(f"{name:36s} {us:8.1f} µs")


if __name__ == "__main__":
    main()
