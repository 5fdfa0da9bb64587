"""Helpers of the scheme tests: configured components and cached simulated logs."""

from __future__ import annotations

from functools import cache
from pathlib import Path

from hydra.utils import instantiate
from omegaconf import OmegaConf

from fusion_arch.experiment import instantiate_scheme
from fusion_arch.log import SensorLog
from fusion_arch.schemes.base import FilterSettings, Scheme
from fusion_arch.simulation import simulate

CONF = Path(__file__).resolve().parents[2] / "conf"
SCHEMES = sorted(p.stem for p in (CONF / "scheme").glob("*.yaml"))


@cache
def component(group: str, name: str):
    return instantiate(OmegaConf.load(CONF / group / f"{name}.yaml"))


def make_scheme(
    name: str,
    sensors: str = "mems_2012",
    rate_hz: float = 10.0,
    backend: str = "numpy",
    gating: str = "field_strength",
    sequential_update: bool = True,
) -> Scheme:
    return instantiate_scheme(
        OmegaConf.load(CONF / "scheme" / f"{name}.yaml"),
        FilterSettings.from_config(rate_hz, backend, sequential_update),
        component("gating", gating),
        component("sensors", sensors),
    )


@cache
def simulated(scenario: str, sensors: str, runs: int, seed: int = 2012) -> SensorLog:
    return simulate(
        component("scenario", scenario), component("sensors", sensors), runs=runs, seed=seed
    )


#: The schemes that run the filtering loop (the baselines do not).
FILTERED = [s for s in SCHEMES if make_scheme(s).uses_filter]
