"""Run machinery: training runs on disk (spec, metrics, checkpoints, resume, evaluation), the prior
data a run hands its learner, and sweep jobs with the engines that run them (local pool, Ray)."""
