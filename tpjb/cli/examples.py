"""``tpjb examples``: list the bundled cases, or copy them into a folder.

    tpjb examples [--copy DIR]

The documentation's commands name them as ``examples/NAME``: ``tpjb examples --copy
examples`` makes those commands run as printed in any folder. Exit codes: 0 done, 2 bad input
(one line: a target that is not a folder, or a file that exists there; nothing copied).
"""

from __future__ import annotations


def register(p) -> None:
    p.add_argument("--copy", metavar="DIR",
                   help="copy every bundled file into DIR (created if missing; an existing file "
                        "there is never overwritten)")
    p.set_defaults(run=_run)


def _run(args) -> int:
    from tpjb.examples import CASES, copy

    if args.copy is None:
        width = max(map(len, CASES))
        print("\n".join(f"{name:{width}s}  {what}" for name, what in CASES.items()))
    else:
        copied = copy(args.copy)
        print(f"copied {len(copied)} files into {args.copy}")
    return 0
