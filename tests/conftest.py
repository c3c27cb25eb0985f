import os
import sys
import tempfile

# the compiled-NLP cache of a test run lives in a folder of its own (cold at every run, nothing
# written to the user's cache)
os.environ["SBOPT_CACHE_DIR"] = tempfile.mkdtemp(prefix="sbopt-test-cache-")
# ... and no test reads another's family outcomes (a test that patches the solver must solve);
# tests/test_cache.py turns them on where it tests them
os.environ["SBOPT_NO_RESULT_CACHE"] = "1"

import matplotlib

matplotlib.use("Agg")
sys.path.insert(0, os.path.dirname(__file__))  # tests/layouts.py and other helpers

from hypothesis import settings  # noqa: E402

# Property tests draw the same examples on every run (results stay the same from run to run);
# set HYPOTHESIS_PROFILE=explore to draw fresh ones.
settings.register_profile("repeatable", derandomize=True, deadline=None)
settings.register_profile("explore", deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))
