"""The update speed-ups change no result beyond what they are allowed to (issue 15, part 2)."""

import copy

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from coohoi_baselines.amp.config import preset  # noqa: E402
from coohoi_baselines.amp.trainer import AmpTrainer, make_adam  # noqa: E402
from coohoi_baselines.common.collect import GROUP  # noqa: E402

ENV = {"max_episode_steps": 6, "agent_distance": (1.0, 2.0), "target_distance": (1.0, 2.0)}
CPU_ACTOR = {"actor_hidden": (256, 256)}  # the cpu preset's actor: bf16 error grows with width


def _trainer(**kw):
    return AmpTrainer(preset("tiny", env_kwargs=dict(ENV), seed=4, **kw), None)


def _params(tr):
    return {f"{n}.{k}": v.detach().clone() for n, m in (("p", tr.policy), ("v", tr.value), ("d", tr.disc))
            for k, v in m.state_dict().items()}


def test_bf16_leaves_the_ppo_ratio_within_1e3_of_fp32():
    tr = _trainer(bf16=True, net=CPU_ACTOR)
    try:
        tr.iteration()  # trained a little, normalisers folded in
        with torch.no_grad():  # a policy with means of the size training produces
            tr.policy.mlp[-1].weight.normal_(0, 0.05)
        td, _, _ = tr._rollout()
        flat = td.reshape(-1)
        action = flat.get((GROUP, "action"))
        with torch.no_grad():
            lp32 = tr.actor.get_dist(flat.clone(False)).log_prob(action)
            with tr._autocast():
                lp16 = tr.actor.get_dist(flat.clone(False)).log_prob(action)
        ratio = (lp16 - lp32).exp()
        assert (ratio - 1).abs().max() < 1e-3
    finally:
        tr.close()


def test_adam_implementations_agree():
    base = _trainer()
    try:
        td, amp, _ = base._rollout()
        start = (copy.deepcopy(base.policy.state_dict()), copy.deepcopy(base.value.state_dict()),
                 copy.deepcopy(base.disc.state_dict()))
        out = {}
        for impl in ("single", "foreach", "fused"):
            base.policy.load_state_dict(start[0]), base.value.load_state_dict(start[1])
            base.disc.load_state_dict(start[2])
            ps = [p for p in list(base.policy.parameters()) + list(base.value.parameters()) if p.requires_grad]
            base.optim = make_adam(ps, base.cfg.lr, impl)
            base.disc_optim = make_adam(list(base.disc.parameters()), base.cfg.lr, impl)
            torch.manual_seed(11)
            base.np_rng = __import__("numpy").random.default_rng(11)
            base.replay.empty()
            base._update(td, amp, base._ppo_step)
            out[impl] = _params(base)
        for impl in ("foreach", "fused"):
            for k, v in out["single"].items():
                assert torch.allclose(out[impl][k], v, atol=1e-6, rtol=1e-5), (impl, k)
    finally:
        base.close()


def test_minibatches_of_the_selected_keys_give_the_same_update():
    tr = _trainer()
    try:
        td, amp, _ = tr._rollout()
        mods, opts = (tr.policy, tr.value, tr.disc), (tr.optim, tr.disc_optim)
        state = copy.deepcopy(([m.state_dict() for m in mods], [o.state_dict() for o in opts]))
        results = []
        for keys in (tr._ppo_keys, list(td.keys(True, True))):
            for m, sd in zip(mods, copy.deepcopy(state[0])):
                m.load_state_dict(sd)
            for o, sd in zip(opts, copy.deepcopy(state[1])):
                o.load_state_dict(sd)
            tr.replay.empty()
            tr._ppo_keys = keys
            torch.manual_seed(5)
            tr.np_rng = __import__("numpy").random.default_rng(5)
            tr._update(td, amp, tr._ppo_step)
            results.append(_params(tr))
        for k, v in results[0].items():
            assert torch.equal(v, results[1][k]), k
    finally:
        tr.close()


def test_bad_adam_impl_is_named():
    with pytest.raises(ValueError, match="adam_impl='sgd'"):
        preset("tiny", adam_impl="sgd")


@pytest.mark.parametrize("distribution", ["normal", "tanh_normal"])
def test_actor_module_matches_tensordict_module_and_skips_from_any(distribution, monkeypatch):
    # the actor's policy module writes what TensorDictModule would (same keys, values, samples and
    # state-dict keys), without TensorDict.from_any: in tensordict 0.14 that searches sys.path for
    # pandas on every output of every collection step (issue 15)
    from tensordict import TensorDict
    from tensordict.nn import TensorDictModule
    from torchrl.envs.utils import ExplorationType, set_exploration_type
    from torchrl.modules import IndependentNormal, ProbabilisticActor, TanhNormal

    from coohoi_baselines.common.networks import NetConfig, PolicyNet, make_actor

    policy = PolicyNet(298, 28, NetConfig(actor_hidden=(32,), distribution=distribution))
    actor = make_actor(policy, distribution=distribution)
    g = (GROUP,)
    dist, kw = (IndependentNormal, {"tanh_loc": False}) if distribution == "normal" else (TanhNormal, {"low": -1.0, "high": 1.0})
    reference = ProbabilisticActor(
        TensorDictModule(policy, in_keys=[g + ("observation",)], out_keys=[g + ("loc",), g + ("scale",)]),
        in_keys={"loc": g + ("loc",), "scale": g + ("scale",)}, out_keys=[g + ("action",)], distribution_class=dist,
        distribution_kwargs=kw, return_log_prob=True, log_prob_key=g + ("action_log_prob",))
    assert list(actor.state_dict()) == list(reference.state_dict())
    td = TensorDict({g + ("observation",): torch.randn(16, 1, 298)}, [16])
    for kind in (ExplorationType.RANDOM, ExplorationType.DETERMINISTIC):
        with set_exploration_type(kind), torch.no_grad():
            torch.manual_seed(3)
            want = reference(td.clone())
            torch.manual_seed(3)
            with monkeypatch.context() as m:
                m.setattr(TensorDict, "from_any", classmethod(lambda cls, *a, **k: pytest.fail("from_any called")))
                got = actor(td.clone())
        assert set(got.keys(True, True)) == set(want.keys(True, True))
        for key in want.keys(True, True):
            assert torch.equal(got.get(key), want.get(key)), (kind, key)
