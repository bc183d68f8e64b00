"""The long profile of the fuzz tests (tests/test_fuzz.py, tests/test_fuzz_files.py): 500
mutants of the bundled cases (isothermal, sump-fed, TEHD) and 200 of the lube-oil test plant,
each one numeric value made absurd, solved through the CLI with a 5 s budget; 500 each of
byte-mutated and member-mutated reduced models, byte-mutated laws files and damaged, linked
or special store records. Prints the counts (answer, bad input, no solution); a traceback, a
run past its budget, a hang or an answer failing its own check fails.

    python benchmarks/fuzz_configs.py
"""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

if __name__ == "__main__":
    env = {**os.environ, "TPJB_FUZZ": "long", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    sys.exit(subprocess.call([sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider",
                              str(ROOT / "tests" / "test_fuzz.py"),
                              str(ROOT / "tests" / "test_fuzz_files.py")], cwd=ROOT, env=env))
