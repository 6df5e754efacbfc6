"""Thin faces over the batched core: Gymnasium single and vector envs, the native TorchRL env, and
the cooperative pieces the PettingZoo face (``coohoi_envs.coop_carry_v0``) shares with them."""
