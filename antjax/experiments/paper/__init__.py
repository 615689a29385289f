"""The paper's experiments (SPEC §5), one module each: what it evolves, how its runs are
summarised, its figure and its section of docs/results.md (``antjax.experiments.registry``
lists them; ``settings`` holds what several share)."""
