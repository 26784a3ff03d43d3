"""The order in which the suite's files run (the fixtures are in tests/conftest.py)."""

#: The files that take longest (measured, idle 2-core machine: 25 to 55 s each), run first, in this order,
#: so that the two pytest-xdist processes finish together (pyproject: --dist loadfile
#: --no-loadscope-reorder); every other file follows in its usual order. Only the order changes.
SLOW_FIRST = (
    "tests/test_browser.py",
    "tests/test_pipeline.py",
    "tests/test_ulp.py",
    "notebooks/05_open_questions.ipynb",
    "notebooks/01_recording.ipynb",
    "notebooks/02_network_and_bptt.ipynb",
    "tests/test_sweep.py",
    "tests/test_exercises.py",
    "notebooks/00_the_question_and_the_world.ipynb",
    "notebooks/04_what_the_words_mean.ipynb",
    "tests/test_faults.py",
)


def pytest_collection_modifyitems(config, items):
    """The slowest files first (:data:`SLOW_FIRST`); the order inside each file is kept."""
    rank = {name: i for i, name in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(item.nodeid.split("::")[0], len(rank)))
