import pytest

from aemcarl.errors import AemcarlError, ConfigError
from aemcarl.sim import make_config
from aemcarl.sim.humans.base import HUMAN_MODELS
from aemcarl.sim.rewards import REWARDS, VanillaReward, register_reward


@pytest.fixture
def clean_registries():
    humans, rewards = dict(HUMAN_MODELS._entries), dict(REWARDS._entries)
    yield
    HUMAN_MODELS._entries, REWARDS._entries = humans, rewards


def test_a_taken_name_is_refused_not_overwritten(clean_registries):
    with pytest.raises(ConfigError, match="reward 'vanilla' is already registered"):
        register_reward("vanilla", VanillaReward)
    with pytest.raises(ConfigError, match="human model 'orca' is already registered"):
        HUMAN_MODELS.register("orca", object)
    assert REWARDS.factory("vanilla") is VanillaReward


def test_configs_accept_what_the_registries_hold(clean_registries):
    with pytest.raises(AemcarlError, match="unknown reward 'gentle'"):
        make_config("paper", reward={"kind": "gentle"})
    register_reward("gentle", VanillaReward)
    assert make_config("paper", reward={"kind": "gentle"}).reward.kind == "gentle"
    with pytest.raises(AemcarlError, match="did you mean 'social_force'"):
        make_config("paper", human_policy="social_forc")
