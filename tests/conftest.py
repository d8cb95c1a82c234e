import pytest

from losca import load_scenario


@pytest.fixture(scope="session")
def scenario1():
    return load_scenario("paper-scenario-1-v1")


@pytest.fixture(scope="session")
def scenario2():
    return load_scenario("paper-scenario-2-v1")


def with_rate(scenario, rate):
    return scenario.model_copy(update={"simulation": scenario.simulation.model_copy(update={"control_rate": rate})})
