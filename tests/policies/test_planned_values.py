"""`planned_values`' wall rules, as invariants over any candidates' rewards, values and events."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from aemcarl.policies.base import planned_values
from aemcarl.sim.dynamics import Event

B, K = 3, 6
finite = st.floats(-10, 10, allow_nan=False)
events = hnp.arrays(np.int64, (B, K), elements=st.sampled_from([int(e) for e in Event]))


@settings(max_examples=200, deadline=None)
@given(reward=hnp.arrays(np.float64, (B, K), elements=finite), values=hnp.arrays(np.float64, (B, K), elements=finite),
       v_pref=hnp.arrays(np.float64, (B,), elements=st.floats(0.5, 1.5)), event=events)
def test_a_wall_is_chosen_only_when_every_move_collides_and_then_at_its_reward(reward, values, v_pref, event):
    plain = planned_values(reward, values, 0.9, 0.25, v_pref)
    q = planned_values(reward, values, 0.9, 0.25, v_pref, event)
    wall = event == Event.COLLISION_OBSTACLE
    free = ~wall & (event != Event.COLLISION)
    assert np.array_equal(q[~wall], plain[~wall])  # people and free moves: CrowdNav's values, bit for bit
    for b in range(B):
        if free[b].any():
            assert not wall[b, q[b].argmax()] and np.all(q[b, wall[b]] == -np.inf)
        else:
            assert np.array_equal(q[b, wall[b]], reward[b, wall[b]])


@given(event=hnp.arrays(np.int64, (B, K), elements=st.sampled_from(
    [int(e) for e in Event if e != Event.COLLISION_OBSTACLE])))
def test_without_a_wall_the_events_change_nothing(event):
    rng = np.random.default_rng(0)
    reward, values, v_pref = rng.normal(size=(B, K)), rng.normal(size=(B, K)), np.ones(B)
    assert np.array_equal(planned_values(reward, values, 0.9, 0.25, v_pref, event),
                          planned_values(reward, values, 0.9, 0.25, v_pref))
