#!/usr/bin/env python3
"""Run import-surface on mutated copies of every reader fixture and count the outcomes.

    nice -n 10 python3 scripts/mutate-fixtures.py --bin target/fast/import-surface \
        --seed 40 --per-fixture 250 --jobs 2 --memory-mb 2048 --cpu-seconds 10

Only the Python standard library is used. Every fixture under tests/fixtures (README, LICENSE
and JSON files aside: sidecars and reference values) gets --per-fixture mutants, made deterministically from --seed and
the fixture's name, so the same command makes the same cases:

  truncate   the file cut at an offset (a quarter of them within the first 4 KiB);
  flip       1 to 8 bytes XOR-ed with a random byte (mostly within the first 64 KiB, where
             the headers are);
  field      a 16-, 32- or 64-bit little- or big-endian word that holds a small positive number
             (a likely size, count or offset) set to 0, -1, a large or the largest value;
  number     a decimal number in a text header replaced by 0, -1, a huge, negative or
             non-finite one;
  repeat     a section of the file repeated in place (duplicated chunks, directories, tags);
  cut        a section of the file removed.

Each mutant runs under `ulimit -v` (--memory-mb) and a CPU limit (--cpu-seconds), with a wall
limit of three times that, writing to a scratch folder that is emptied after every case. An
outcome is one of: refusal (exit 2 and one `import-surface: error:` line), success (exit 0),
exit-1, exit-2-unclear (exit 2 without that one line), panic (exit 101), over-memory (an
allocation failure under the address-space limit), abort (another signal), timeout. The counts
per reader and outcome go to standard output as a Markdown table; every case that is a panic,
abort, over-memory or timeout is written to --keep (default: a folder named after the scratch
folder with `-mutants` appended, beside it) so that it can be replayed.
"""
import argparse
import collections
import concurrent.futures
import os
import re
import resource
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import zlib
import random
from pathlib import Path

SKIP = re.compile(r"(README\.md|\.LICENSE|\.json)$")
# Extra arguments a fixture needs to be imported at all (a .npy carries no pixel size).
EXTRA = {".npy": ["--pixel-size", "1e-9", "--unit", "m"]}
BAD = ("panic", "abort", "over-memory", "timeout")
OUTCOMES = ("refusal", "success", "exit-1", "exit-2-unclear") + BAD
HEADER = 1 << 16
NUMBER = re.compile(rb"(?<![A-Za-z0-9_.])[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?")


def fixtures(root):
    return sorted(p for p in root.rglob("*") if p.is_file() and not SKIP.search(p.name))


def offset(rng, size, near_start):
    """An offset in [0, size), within the first `near_start` bytes three times in four."""
    if size == 0:
        return 0
    if rng.random() < 0.75:
        return rng.randrange(min(size, near_start))
    return rng.randrange(size)


def truncate(rng, data):
    return data[: offset(rng, len(data), 4096) if rng.random() < 0.25 else rng.randrange(len(data) + 1)]


def flip(rng, data):
    out = bytearray(data)
    for _ in range(rng.randint(1, 8)):
        at = offset(rng, len(out), HEADER)
        out[at] ^= rng.randrange(1, 256)
    return bytes(out)


def small_words(data, width, order):
    """Offsets (aligned to 2) in the header region of words between 1 and 2^24."""
    fmt = order + {2: "H", 4: "I", 8: "Q"}[width]
    end = min(len(data), HEADER) - width
    return [i for i in range(0, max(end, 0), 2) if 0 < struct.unpack_from(fmt, data, i)[0] < 1 << 24]


def field(rng, data, cache):
    width = rng.choice((2, 4, 4, 8))
    order = rng.choice("<>")
    key = (width, order)
    if key not in cache:
        cache[key] = small_words(data, width, order)
    spots = cache[key]
    if not spots:
        return flip(rng, data)
    at = rng.choice(spots)
    bits = 8 * width
    value = rng.choice(
        (0, (1 << bits) - 1, (1 << (bits - 1)) - 1, 1 << (bits - 1), (1 << (bits - 1)) + 1, 1 << (bits - 2), 1 << (bits // 2))
    )
    if width >= 4 and rng.random() < 0.3:
        value = struct.unpack_from(order + {4: "I", 8: "Q"}[width], data, at)[0] * rng.choice((256, 4096, 65536))
        value &= (1 << bits) - 1
    out = bytearray(data)
    out[at : at + width] = value.to_bytes(width, "little" if order == "<" else "big")
    return bytes(out)


def number(rng, data, cache):
    if "numbers" not in cache:
        cache["numbers"] = [m.span() for m in NUMBER.finditer(data[:HEADER])]
    spans = cache["numbers"]
    if not spans:
        return field(rng, data, cache)
    start, end = rng.choice(spans)
    text = rng.choice((b"0", b"-1", b"-99999", b"99999999999", b"4294967296", b"1e308", b"1e999", b"-1e308", b"nan", b"inf", b"1e-320"))
    return data[:start] + text + data[end:]


def repeat(rng, data):
    if len(data) < 2:
        return data * 2
    start = offset(rng, len(data), HEADER)
    length = rng.randint(1, min(len(data) - start, rng.choice((16, 256, 4096, 65536))))
    times = rng.choice((1, 2, 16))
    return data[: start + length] + data[start : start + length] * times + data[start + length :]


def cut(rng, data):
    if len(data) < 2:
        return data[:0]
    start = offset(rng, len(data), HEADER)
    length = rng.randint(1, min(len(data) - start, rng.choice((4, 64, 1024, 65536))))
    return data[:start] + data[start + length :]


KINDS = (("truncate", 2), ("flip", 3), ("field", 4), ("number", 2), ("repeat", 2), ("cut", 1))


def mutants(path, seed, count):
    """The fixture's `count` mutants: (index, kind, bytes), the same for the same seed."""
    data = path.read_bytes()
    rng = random.Random(seed * 1_000_003 + zlib.crc32(path.name.encode()))
    names = [k for k, w in KINDS for _ in range(w)]
    cache = {}
    for i in range(count):
        kind = names[i % len(names)]
        if kind in ("field", "number"):
            out = globals()[kind](rng, data, cache)
        else:
            out = globals()[kind](rng, data)
        yield i, kind, out


def limits(memory, cpu):
    def apply():
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
        resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 1))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))

    return apply


def classify(proc, timed_out):
    if timed_out:
        return "timeout"
    err = proc.stderr.decode("utf-8", "replace")
    rc = proc.returncode
    if rc == 0:
        return "success"
    if rc == 2:
        errors = [line for line in err.splitlines() if line.startswith("import-surface: error: ")]
        lines = [line for line in err.splitlines() if not line.startswith("import-surface: warning: ")]
        return "refusal" if len(errors) == 1 and len(lines) == 1 else "exit-2-unclear"
    if rc == 1:
        return "exit-1"
    if rc == 101 or "panicked at" in err:
        return "panic"
    if rc in (-signal.SIGXCPU, -signal.SIGKILL):
        return "timeout"
    if "memory allocation of" in err or "capacity overflow" in err:
        return "over-memory"
    return "abort"


def run_case(args, scratch, fixture, index, kind, data):
    folder = Path(tempfile.mkdtemp(dir=scratch))
    try:
        source = folder / fixture.name
        source.write_bytes(data)
        cmd = [str(args.bin), str(source), "-o", str(folder / "out.npy")] + EXTRA.get(fixture.suffix, [])
        try:
            proc = subprocess.run(
                cmd,
                capture_output=True,
                timeout=3 * args.cpu_seconds,
                preexec_fn=limits(args.memory_mb << 20, args.cpu_seconds),
            )
            outcome = classify(proc, False)
            message = proc.stderr.decode("utf-8", "replace").strip().splitlines()[-1:] or [""]
        except subprocess.TimeoutExpired:
            outcome, message = "timeout", [""]
        if outcome in BAD:
            keep = Path(args.keep) / f"{fixture.stem}-{index:05d}-{kind}{fixture.suffix}"
            keep.parent.mkdir(parents=True, exist_ok=True)
            keep.write_bytes(data)
        return fixture, index, kind, outcome, message[0][:200]
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def bounded(pool, args, scratch, fixture):
    """The fixture's cases run on the pool, in order, with at most 2 × --jobs mutants in memory."""
    pending = collections.deque()
    for m in mutants(fixture, args.seed, args.per_fixture):
        pending.append(pool.submit(run_case, args, scratch, fixture, *m))
        if len(pending) >= 2 * args.jobs:
            yield pending.popleft().result()
    while pending:
        yield pending.popleft().result()


def reader_of(args, fixture):
    """The format import-surface names for the unmutated fixture (its extension where refused)."""
    proc = subprocess.run([str(args.bin), "--list", str(fixture)] + EXTRA.get(fixture.suffix, []), capture_output=True)
    rows = proc.stdout.decode().strip().splitlines()
    if proc.returncode == 0 and len(rows) > 1:
        return rows[-1].rsplit(",", 1)[-1]
    return {".xlsx": "mitutoyo", ".hfm": "profile", ".csv": "profile", ".opdx": "opdx", ".npy": "npy"}.get(
        fixture.suffix, fixture.suffix.lstrip(".")
    )


def table(counts, total):
    present = [o for o in OUTCOMES if any(c[o] for c in counts.values()) or o in BAD]
    lines = ["| reader | fixtures | cases | " + " | ".join(present) + " |", "|---" * (len(present) + 3) + "|"]
    for reader in sorted(counts):
        c = counts[reader]
        lines.append(
            f"| {reader} | {c['fixtures']} | {sum(c[o] for o in OUTCOMES)} | " + " | ".join(str(c[o]) for o in present) + " |"
        )
    lines.append(
        f"| all | {sum(c['fixtures'] for c in counts.values())} | {total} | "
        + " | ".join(str(sum(c[o] for c in counts.values())) for o in present)
        + " |"
    )
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin", default="target/fast/import-surface")
    parser.add_argument("--fixtures", default="tests/fixtures")
    parser.add_argument("--seed", type=int, default=40)
    parser.add_argument("--per-fixture", type=int, default=250)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--memory-mb", type=int, default=2048)
    parser.add_argument("--cpu-seconds", type=int, default=10)
    parser.add_argument("--only", default="", help="a regular expression: only fixtures whose name matches")
    parser.add_argument("--keep", default="", help="folder for the failing mutants")
    args = parser.parse_args()
    scratch = Path(tempfile.mkdtemp(prefix="mutate-fixtures-"))
    args.keep = args.keep or str(scratch.parent / f"{scratch.name}-mutants")
    chosen = [f for f in fixtures(Path(args.fixtures)) if re.search(args.only, f.name)]
    counts = collections.defaultdict(collections.Counter)
    total = 0
    try:
        with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
            for fixture in chosen:
                reader = reader_of(args, fixture)
                counts[reader]["fixtures"] += 1
                for _, index, kind, outcome, message in bounded(pool, args, scratch, fixture):
                    counts[reader][outcome] += 1
                    total += 1
                    if outcome in BAD:
                        print(f"{outcome}: {fixture.name} #{index} ({kind}): {message}", file=sys.stderr)
                print(f"{fixture.name} ({reader}): {dict((o, counts[reader][o]) for o in OUTCOMES if counts[reader][o])}", file=sys.stderr)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    print(table(counts, total))
    bad = sum(c[o] for c in counts.values() for o in BAD)
    print(f"\n{total} cases, {bad} panics, aborts, over-memory or timeouts; failing mutants in {args.keep}", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
