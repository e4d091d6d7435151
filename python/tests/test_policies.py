"""Policies: geonav's inference, export to PyTorch's layout, load_policy."""

import numpy as np
import pytest
import torch

import geonav


def observations(n, seed=0):
    """``n`` observations the env really gives (region A, random actions)."""
    env = geonav.NavVectorEnv(8, region="A")
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    while sum(len(o) for o in out) < n:
        obs, *_ = env.step(rng.uniform(-1, 1, (8, 2)).astype(np.float32))
        out.append(obs)
    return np.concatenate(out)[:n]


FLOAT32 = {"rtol": 1.3e-6, "atol": 1e-5}


def test_an_exported_policy_acts_in_pytorch_as_in_geonav(trained_run, run_geonav, tmp_path):
    out = tmp_path / "policy.torch.safetensors"
    run_geonav("export", "--policy", trained_run, "--format", "torch", "--out", out)
    ours = geonav.Policy(trained_run)
    module = geonav.load_policy(out)
    assert isinstance(module, torch.nn.Module)
    assert module.fc1.weight.shape == (400, ours.obs_dim)
    assert module.geonav_meta["observation"]["mode"] == "heading"
    obs = observations(1000)
    with torch.no_grad():
        theirs = module(torch.from_numpy(obs)).numpy()
    # Two float32 implementations of 400 x 300 layers sum in different orders; this is
    # torch.testing's float32 tolerance (differences seen: up to about 1e-6).
    np.testing.assert_allclose(theirs, ours(obs), **FLOAT32)


def test_load_policy_reads_run_dirs_checkpoints_and_the_numpy_backend(trained_run):
    checkpoint = sorted((trained_run / "checkpoints").glob("*.safetensors"))[-1]
    obs = observations(50, seed=1)
    reference = geonav.Policy(trained_run)(obs)
    for path in (trained_run, trained_run / "checkpoints", checkpoint):
        np.testing.assert_allclose(geonav.load_policy(path, backend="numpy")(obs), reference, **FLOAT32)
        with torch.no_grad():
            np.testing.assert_allclose(geonav.load_policy(path)(torch.from_numpy(obs)).numpy(), reference, **FLOAT32)
    single = geonav.Policy(trained_run)(obs[0])
    assert single.shape == (2,)


def test_bad_policy_files_are_named(tmp_path):
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(b"not a safetensors file at all")
    with pytest.raises(ValueError, match="not a safetensors file"):
        geonav.load_policy(bad)
    with pytest.raises(ValueError, match="no such file"):
        geonav.Policy(tmp_path / "missing.safetensors")
    with pytest.raises(ValueError, match="backend"):
        geonav.load_policy(bad, backend="jax")
