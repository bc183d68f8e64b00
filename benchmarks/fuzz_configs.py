"""The long profile of the fuzz tests (tests/test_fuzz.py, tests/test_fuzz_files.py): 500
mutants of the bundled cases (isothermal, sump-fed, TEHD) and 200 of the lube-oil test plant,
each one numeric value made absurd, solved through the CLI with a 5 s budget; 500
each of the plant's simulation and optimisation (`network simulate`, `network optimise`: a
number made absurd, two at once, a value of the wrong type, a key removed or unknown, the
events or the optimisation's names mutated), of the test rig's rotor (`rotor`: its file, the
speed lists included, or an option) and of the mechanical and thermal transients
(`transient`: a value of the case or --t-end, 3 s budgets); 500 each of byte-mutated and
member-mutated reduced models, byte-mutated laws files and damaged, linked or special store
records. Prints the counts per kind (answer, bad input, no solution; every mutant distinct;
the most one ran past its budget); a traceback, a run past its budget, a hang or an answer
failing its own check fails.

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
