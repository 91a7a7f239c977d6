"""Baselines from other libraries, flown by bcpilot's own companion and evaluation.

``baselines.imitation_bc``: HumanCompatibleAI's ``imitation`` (BC and DAgger) trained on
bcpilot's demonstrations and exported to bcpilot's policy file (``--pilot bc:PATH``).
It runs in its own environment, ``.venv-baselines`` (``make baselines``), because
``imitation`` pins older Gymnasium and Stable-Baselines3 than bcpilot's; the modules that
import ``imitation`` or ``stable_baselines3`` are imported only there.
``baselines.compare`` runs the whole measurement from the main environment (docs/training.md,
"Baselines: the imitation library").
"""
