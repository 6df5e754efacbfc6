"""collect_ahead: the next batch is collected in a background thread while this one's update runs."""

import copy
import threading

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_baselines.amp.config import preset  # noqa: E402
from coohoi_baselines.amp.trainer import AmpTrainer  # noqa: E402
from coohoi_baselines.common.collect import GROUP  # noqa: E402

ENV = {"max_episode_steps": 6, "agent_distance": (1.0, 2.0), "target_distance": (1.0, 2.0),
       "layout": "aligned", "handle": "facing"}
LOG_PROB = (GROUP, "action_log_prob")


def tiny(**kw):
    kw.setdefault("total_frames", 10_000)
    return preset("tiny", env_kwargs=dict(ENV), seed=3, critic_warmup_iters=0, collect_ahead=True, **kw)


def _log_prob(actor, td):
    with torch.no_grad():
        dist = actor.get_dist(td.select((GROUP, "observation")))
        return dist.log_prob(td.get((GROUP, "action")))


def test_the_next_batch_is_collected_with_the_weights_before_the_update():
    tr = AmpTrainer(tiny(), None)
    try:
        before = copy.deepcopy(tr.actor)  # θ_0: collects batch 0 and, during its update, batch 1
        tr.iteration()
        assert tr._ahead is not None  # batch 1 was collected while batch 0's update ran
        td1, _, _ = tr._ahead.result()
        stored = td1.get(LOG_PROB)
        assert torch.allclose(_log_prob(before, td1), stored, atol=1e-5)
        # the update changed the weights: the stored log-probs are not the updated policy's
        assert not torch.allclose(_log_prob(tr.actor, td1), stored, atol=1e-3)
        m = tr.iteration()  # the update on batch 1 (PPO one update behind) runs and is finite
        assert all(v == v for k, v in m.items() if k.startswith("loss"))
        assert tr.frames == 2 * tr.cfg.frames_per_iteration
    finally:
        tr.close()


def test_no_batch_is_in_flight_when_a_checkpoint_is_written_and_the_run_resumes(tmp_path):
    run = tmp_path / "run"
    tr = AmpTrainer(tiny(checkpoint_every=2), run, tensorboard=False)
    try:
        tr.iteration()  # iteration 1: no checkpoint after it, so it collected ahead
        assert tr._ahead is not None
        tr.iteration()  # iteration 2 ends in a checkpoint: nothing collected ahead of it
        assert tr._ahead is None
        tr.save()
        state = tr.collector.state_dict()
    finally:
        tr.close()
    again = AmpTrainer(tiny(checkpoint_every=2), run, resume=True, tensorboard=False)
    try:
        assert again.iteration_count == 2
        got = again.collector.state_dict()
        saved, loaded = dict((tuple(k), v) for k, v in state["td"]), dict((tuple(k), v) for k, v in got["td"])
        obs = (GROUP, "observation")
        assert torch.equal(loaded[obs], saved[obs])  # it continues from the observation it saved
        again.iteration()
        assert again.iteration_count == 3
    finally:
        again.close()


def test_the_start_mix_never_changes_during_a_collection():
    cfg = tiny(curriculum={"enabled": True, "smoothing": 0.0, "min_episodes": 1, "approach_scale_start": 0.4})
    tr = AmpTrainer(cfg, None)
    busy, changed_mid_collection = [False], []
    collect, set_mix, advance = tr.collector.collect, tr.env.set_start_mix, tr._advance_curriculum
    advanced = threading.Event()

    def tracked_collect(*a, **k):
        busy[0] = True
        try:
            if threading.current_thread() is not threading.main_thread():
                advanced.wait(10)  # in flight until the iteration's curriculum step is done
                advanced.clear()
            return collect(*a, **k)
        finally:
            busy[0] = False

    def tracked_set_mix(mix):
        changed_mid_collection.append(busy[0])
        return set_mix(mix)

    def tracked_advance(m):
        try:
            return advance(m)
        finally:
            advanced.set()

    tr.collector.collect, tr.env.set_start_mix, tr._advance_curriculum = tracked_collect, tracked_set_mix, tracked_advance
    try:
        tr.curriculum.carry = 0.5  # as if carrying had been learnt: each update moves the mix
        for _ in range(4):
            tr.iteration()
        assert changed_mid_collection and not any(changed_mid_collection)
    finally:
        tr.close()


def test_collect_ahead_refuses_remote_collection():
    with pytest.raises(ValueError, match="collect_ahead needs in-process collection"):
        tiny(collector_workers=2)


def test_command_line_booleans_and_non_booleans():
    from coohoi_baselines.amp.config import parse_assignments

    assert parse_assignments(["collect_ahead=true", "bf16=False"]) == {"collect_ahead": True, "bf16": False}
    assert preset("cpu-curriculum", **parse_assignments(["collect_ahead=true"])).collect_ahead is True
    with pytest.raises(ValueError, match="collect_ahead must be true or false, got 'yes'"):
        preset("tiny", collect_ahead="yes")


def test_env_threads_sets_the_in_process_envs_physics_threads():
    tr = AmpTrainer(tiny(env_threads=3), None)
    try:
        assert getattr(tr.env, "base_env", tr.env).core.batch.nthread == 3
        tr.iteration()  # collects ahead on three physics threads beside the update
    finally:
        tr.close()
    with pytest.raises(ValueError, match="env_threads must be an int >= 0, got -1"):
        tiny(env_threads=-1)
