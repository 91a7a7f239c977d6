"""Training-side processes: the recorder, the dataset builder, behaviour cloning,
fine-tuning and export (``python -m training --help``).

Stages pass files: ``record`` writes tlogs, ``dataset`` turns tlogs into a
dataset ``.npz`` (samples + metadata), ``train`` / ``finetune`` write a
checkpoint ``.pt`` and, next to it, the numpy policy file the companion flies.
This package imports ``flightmath`` and ``common``, never ``sim_bridge`` or
``companion``.
"""
