"""Report of one scripts/mutation.sh group: per-module killed / survived / timeout / equivalent.

Reads mutmut 2's cache (.mutmut-cache, sqlite) of the group's scratch copy, enumerates the
mutants of the current sources with mutmut itself (so a mutant the cache lacks counts as
untested, not as nothing), and matches every survivor against the documented equivalent
mutants of docs/mutation.md: the rows of the table between the markers

    <!-- mutation-equivalents:begin -->  ...  <!-- mutation-equivalents:end -->

with the columns  module | original line | mutated line | why it is equivalent  (code in
backticks, a literal ``|`` written ``\\|``). A row matches a mutant of that module whose
source line and mutated line equal the two code columns (stripped): a description that
survives edits elsewhere in the file, unlike mutmut's numeric ids or line numbers.

Kill rate = killed / (all − equivalents); "suspicious" (killed, but slowly) counts as killed;
a mutmut timeout counts as not killed. Exit 0 at or above --min-rate, 1 below, 2 on errors.
"""

from __future__ import annotations

import argparse
import os
import re
import sqlite3
import sys
from collections import Counter, defaultdict

BEGIN = "<!-- mutation-equivalents:begin -->"
END = "<!-- mutation-equivalents:end -->"


def _cells(row: str) -> list[str]:
    row = row.strip()
    if row.startswith("|"):
        row = row[1:]
    if row.endswith("|") and not row.endswith("\\|"):
        row = row[:-1]
    return [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", row)]


def _code(cell: str) -> str:
    cell = cell.strip()
    if len(cell) >= 2 and cell[0] == cell[-1] == "`":
        cell = cell[1:-1]
    return cell.strip()


def read_equivalents(path: str) -> dict[tuple[str, str, str], str]:
    """{(module path, original line, mutated line): reason} from the marked table."""
    if not os.path.exists(path):
        return {}
    with open(path, encoding="utf-8") as f:
        text = f.read()
    if BEGIN not in text:
        return {}
    block = text.split(BEGIN, 1)[1].split(END, 1)[0]
    out = {}
    for row in block.splitlines():
        if not row.strip().startswith("|"):
            continue
        cells = _cells(row)
        if len(cells) < 4 or set(cells[0]) <= set("-: ") or cells[0].lower() == "module":
            continue
        out[(_code(cells[0]), _code(cells[1]), _code(cells[2]))] = cells[3]
    return out


def mutants_of(sources: str, module: str):
    """[(RelativeMutationID, original line, mutated line)] of the module's current source."""
    from mutmut import ALL, Context, list_mutations, mutate

    path = os.path.join(sources, module)
    with open(path, encoding="utf-8") as f:
        source = f.read()
    lines = source.split("\n")
    out = []
    for mid in list_mutations(Context(source=source, filename=module, mutation_id=ALL)):
        mutated, _ = mutate(Context(source=source, filename=module, mutation_id=mid))
        new = mutated.split("\n")
        n = mid.line_number
        # a mutation may change the line count (e.g. a removed statement); show the line
        after = new[n] if len(new) == len(lines) else "\n".join(
            new[n:n + 1 + len(new) - len(lines)])
        out.append((mid, lines[n], after))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--group", required=True)
    ap.add_argument("--cache", required=True)
    ap.add_argument("--sources", required=True, help="directory the module paths are under")
    ap.add_argument("--equivalents", required=True)
    ap.add_argument("--min-rate", type=float, default=90.0)
    ap.add_argument("--summary", help="append the group's total line to this file")
    ap.add_argument("modules", nargs="+")
    args = ap.parse_args()

    if not os.path.exists(args.cache):
        print(f"no mutmut cache at {args.cache}", file=sys.stderr)
        return 2
    db = sqlite3.connect(args.cache)
    status = {}
    for filename, line_number, line, index, st in db.execute(
            "SELECT s.filename, l.line_number, l.line, m.\"index\", m.status FROM Mutant m "
            "JOIN Line l ON m.line = l.id JOIN SourceFile s ON l.sourcefile = s.id"):
        status[(filename, line_number, line, index)] = st
    equivalents = read_equivalents(args.equivalents)
    used = Counter()

    cols = ("killed", "survived", "timeout", "equivalent", "untested", "all")
    totals = Counter()
    rows = []
    undocumented = defaultdict(list)
    for module in args.modules:
        c = Counter()
        for mid, before, after in mutants_of(args.sources, module):
            st = status.get((module, mid.line_number, mid.line, mid.index), "untested")
            key = (module, before.strip(), after.strip())
            c["all"] += 1
            if st in ("ok_killed", "ok_suspicious"):
                c["killed"] += 1
            elif st == "bad_survived" and key in equivalents:
                c["equivalent"] += 1
                used[key] += 1
            elif st == "bad_survived":
                c["survived"] += 1
                undocumented[module].append((mid.line_number + 1, before.strip(), after.strip()))
            elif st == "bad_timeout":
                c["timeout"] += 1
            else:
                c["untested"] += 1
        totals.update(c)
        rows.append((module, c))

    def rate(c: Counter) -> float:
        denom = c["all"] - c["equivalent"]
        return 100.0 * c["killed"] / denom if denom else 100.0

    width = max(len(m) for m in args.modules + ["total"])
    print()
    print(f"== mutation group {args.group} ==")
    print(f"{'module':<{width}}  " + "  ".join(f"{h:>10}" for h in cols) + "  kill rate")
    for module, c in rows + [("total", totals)]:
        print(f"{module:<{width}}  " + "  ".join(f"{c[h]:>10}" for h in cols)
              + f"  {rate(c):8.1f} %")
    total_rate = rate(totals)
    print(f"kill rate killed/(all - equivalents) = {totals['killed']}/"
          f"{totals['all'] - totals['equivalent']} = {total_rate:.1f} % "
          f"(minimum {args.min_rate:g} %)")
    if undocumented:
        print("\nsurvivors (neither killed nor documented in "
              f"{os.path.relpath(args.equivalents)}):")
        for module, items in undocumented.items():
            for line_number, before, after in items:
                print(f"  {module}:{line_number}\n      - {before}\n      + {after}")
    stale = [k for k in equivalents if k[0] in args.modules and not used[k]]
    if stale:
        print("\nnote: documented equivalents that matched no survivor this run (killed now, or "
              "the line changed):")
        for module, before, after in stale:
            print(f"  {module}: `{before}` -> `{after}`")
    if args.summary:
        with open(args.summary, "a", encoding="utf-8") as f:
            f.write(f"{args.group:<12} killed {totals['killed']}, survived {totals['survived']}, "
                    f"timeout {totals['timeout']}, equivalent {totals['equivalent']}, "
                    f"untested {totals['untested']}, all {totals['all']}: "
                    f"{total_rate:.1f} %\n")
    return 0 if total_rate >= args.min_rate else 1


if __name__ == "__main__":
    sys.exit(main())
