"""Pieces shared by the AMP and MAPPO trainers.

- ``networks``: ``NetConfig``, ``PolicyNet``, ``ValueNet``, ``Discriminator``, ``make_actor``, ``make_critic``
- ``normalization``: ``RunningNorm`` (observations, AMP features), ``RunningValueNorm`` (TorchRL's, values)
- ``ppo``: ``ValueNormClipPPOLoss`` (ClipPPOLoss regressing in normalised value space), ``group_keys``
- ``collect``: ``RolloutCollector`` (batched rollouts + AMP stacking), ``check_finite``, ``NonFiniteError``
- ``checkpoint``: atomic ``save_checkpoint``, ``load_checkpoint`` (weights_only), RNG state capture
- ``env_state``: bit-exact snapshot/restore of a ``CoopCarryTorchEnv`` for exact resumes
- ``envs``: ``make_env`` (Gymnasium id → ``CoopCarryTorchEnv``), ``best_init``
- ``logger``: ``RunLogger`` (metrics.csv + TensorBoard), ``read_metrics``
- ``evaluation``: batched paper-format evaluation; ``video``: mp4 of evaluation episodes
"""
