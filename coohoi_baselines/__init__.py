"""coohoi baselines: TorchRL trainers (AMP for the single-agent skill, MAPPO for cooperation).

Install with the ``baselines`` extra: ``pip install -e .[baselines]``.
"""

__all__: list[str] = []
