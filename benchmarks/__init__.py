"""Performance scripts: qwidget's fast paths measured side by side with the baselines a user
would otherwise write, in the same process, as ratios. Run them all with ``python -m benchmarks``
(``make bench``); see ``benchmarks/README.md`` for how to read the tables.

Benchmarks are not tests: nothing here asserts a time. Correctness of the fast paths is tested
in ``tests/engine``.
"""
