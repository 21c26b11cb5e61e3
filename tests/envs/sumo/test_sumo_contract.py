"""The SUMO corridor passes the same environment contract as the built-in one."""

from __future__ import annotations

import functools

import pytest
from _contract_loader import env_contract

from ecoacc.config.scenario import load_scenario

pytest.importorskip("libsumo")
pytestmark = pytest.mark.sumo

from ecoacc.envs.sumo import SumoCorridorEnv, SumoOptions  # noqa: E402

contract = env_contract()


@functools.cache
def _arcadia():
    return load_scenario("arcadia")


def _factory(**options):
    """A factory of libsumo environments.

    libsumo runs one simulation per process, so a new environment first releases the
    simulation of the previous ones (their next reset starts a new one). This is the documented
    way to use several libsumo environments one after another; check_determinism creates a
    second environment while the first is still open.
    """
    made: list[SumoCorridorEnv] = []

    def make() -> SumoCorridorEnv:
        for env in made:
            env.release()
        env = SumoCorridorEnv(_arcadia(), options=SumoOptions(**options))
        made.append(env)
        return env

    return make


@pytest.mark.parametrize("check", contract.ALL_CHECKS, ids=lambda f: f.__name__)
def test_contract(check):
    check(_factory())


def test_determinism():
    contract.check_determinism(_factory(), seed_dependent=True)
