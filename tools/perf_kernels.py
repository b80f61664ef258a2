"""Where the compiled kernels spend their time (a developer's tool): ``perf`` samples mapped to
the Numba functions, and an annotated disassembly of one of them.

    perf record -k 1 -e cpu-clock -F 2000 -o perf.data \\
        python tools/perf_kernels.py run OUT script.py [args ...]
    python tools/perf_kernels.py report OUT perf.data [--top 15]
    python tools/perf_kernels.py annotate OUT perf.data NAME [--min 1.0]

``run`` executes ``script.py`` (with ``sys.argv`` set to it and its arguments) and at its end
writes ``OUT/symbols.txt`` (address, size and name of every function of the kernels loaded in
the process) and each function's machine code as loaded. ``perf`` cannot name these functions
itself: LLVM loads them, not the dynamic linker. They are read from the object code that Numba
keeps in each kernel's cache file, placed by the kernel's entry point; the helpers a kernel
links are weak symbols of the same object, found the same way. ``NUMBA_ENABLE_PROFILING`` is
no help: it compiles with debug information, which gives slower code (issue 12's fifteenth
pass measured the event loop at 1.13 instead of 1.48 M coll/s). ``report`` counts the samples
per function; ``annotate`` prints the hottest function whose name contains NAME, its
instructions with at least ``--min`` per cent of its samples and a few around them (a sample
lands on the instruction after the one that waited, often after a load that missed or a
mispredicted branch). Needs ``perf`` and ``objdump``; ``cpu-clock`` sampling works in a VM
without hardware counters. It is not a test.
"""

from __future__ import annotations

import bisect
import collections
import ctypes
import glob
import importlib
import os
import pickle
import pkgutil
import runpy
import subprocess
import sys
from pathlib import Path


def _elf_of(obj) -> bytes | None:
    """The first ELF image in an unpickled cache entry (Numba keeps the object code there)."""
    if isinstance(obj, bytes):
        return obj if obj.startswith(b"\x7fELF") else None
    if isinstance(obj, tuple | list):
        for x in obj:
            found = _elf_of(x)
            if found is not None:
                return found
    return None


def _symbols(elf: bytes, scratch: Path) -> list[tuple[int, int, str]]:
    """(offset, size, name) of the defined functions of an object file (``nm -S``)."""
    scratch.write_bytes(elf)
    out = subprocess.run(
        ["nm", "-S", "--defined-only", str(scratch)], capture_output=True, text=True, check=True
    ).stdout
    rows = []
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "tTwW":
            rows.append((int(parts[0], 16), int(parts[1], 16), parts[3]))
    return rows


def write_map(out: Path) -> int:
    """Write ``out/symbols.txt`` and ``out/code/ADDR.bin`` for every loaded kernel of the core."""
    import granulargas._core as core

    code = out / "code"
    code.mkdir(parents=True, exist_ok=True)
    found: dict[int, tuple[int, str]] = {}
    for info in pkgutil.iter_modules(core.__path__):
        module = importlib.import_module(f"granulargas._core.{info.name}")
        for attr in dir(module):
            disp = getattr(module, attr)
            if not getattr(disp, "overloads", None):
                continue
            folder = disp.stats.cache_path
            for cres in disp.overloads.values():
                entry = cres.fndesc.llvm_func_name
                try:
                    addr = cres.library.get_pointer_to_function(entry)
                except Exception:  # not a compiled library (e.g. an object mode fallback)
                    continue
                for path in glob.glob(os.path.join(folder, f"{info.name}.{attr}-*.nbc")):
                    with open(path, "rb") as fh:
                        elf = _elf_of(pickle.load(fh))
                    if elf is None:
                        continue
                    rows = _symbols(elf, out / "object.o")
                    anchor = [off for off, _, name in rows if name == entry]
                    if not anchor:
                        continue  # the cache entry of another signature
                    base = addr - anchor[0]
                    for off, size, name in rows:
                        found[base + off] = (size, f"{info.name}.{attr}:{name}")
    with open(out / "symbols.txt", "w") as fh:
        for addr, (size, name) in sorted(found.items()):
            fh.write(f"{addr:x} {size} {name}\n")
            if 0 < size < (1 << 22):
                machine_code = bytes((ctypes.c_ubyte * size).from_address(addr))
                (code / f"{addr:x}.bin").write_bytes(machine_code)
    return len(found)


def _load(out: Path, perf_data: str):
    funcs = []
    for line in (out / "symbols.txt").read_text().splitlines():
        a, s, n = line.split(maxsplit=2)
        funcs.append((int(a, 16), int(s), n))
    ips = subprocess.run(
        ["perf", "script", "-i", perf_data, "-F", "ip"], capture_output=True, text=True, check=True
    ).stdout.split()
    return funcs, collections.Counter(int(x, 16) for x in ips)


def _owner(funcs, starts, ip):
    k = bisect.bisect_right(starts, ip) - 1
    if k >= 0 and ip < funcs[k][0] + funcs[k][1]:
        return funcs[k]
    return None


def report(out: Path, perf_data: str, top: int) -> None:
    funcs, ips = _load(out, perf_data)
    starts = [f[0] for f in funcs]
    total = sum(ips.values())
    per: collections.Counter = collections.Counter()
    for ip, n in ips.items():
        f = _owner(funcs, starts, ip)
        per[f[2] if f else "(not a kernel: Python, libraries, the OS)"] += n
    print(f"{total} samples")
    for name, n in per.most_common(top):
        print(f"{100 * n / total:6.1f} %  {name[:140]}")


def annotate(out: Path, perf_data: str, name: str, min_pct: float) -> None:
    funcs, ips = _load(out, perf_data)
    best = None
    for addr, size, fname in funcs:
        if name in fname:
            n = sum(v for ip, v in ips.items() if addr <= ip < addr + size)
            if best is None or n > best[0]:
                best = (n, addr, size, fname)
    if best is None:
        sys.exit(f"no kernel function matches {name!r}")
    n, addr, size, fname = best
    print(f"{fname}: {n} samples")
    asm = subprocess.run(
        ["objdump", "-D", "-b", "binary", "-m", "i386:x86-64", f"--adjust-vma={addr:#x}",
         str(out / "code" / f"{addr:x}.bin")],
        capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    lines = []
    for line in asm.splitlines():
        head, _, rest = line.partition(":")
        try:
            ip = int(head.strip(), 16)
        except ValueError:
            continue
        if rest:
            lines.append((ip, ips.get(ip, 0), rest.strip()))
    hot = {k for k, (_, c, _) in enumerate(lines) if n and 100 * c / n >= min_pct}
    shown = sorted({j for k in hot for j in range(max(0, k - 6), min(len(lines), k + 3))})
    prev = -2
    for j in shown:
        if j != prev + 1:
            print("   ...")
        ip, c, text = lines[j]
        print(f"{c:6d} {100 * c / max(n, 1):5.1f} %  {ip:x}: {text[:100]}")
        prev = j


def main(argv: list[str]) -> None:
    if len(argv) >= 3 and argv[0] == "run":
        out = Path(argv[1])
        sys.argv = argv[2:]
        try:
            runpy.run_path(argv[2], run_name="__main__")
        finally:
            print(f"perf_kernels: {write_map(out)} functions mapped into {out}", file=sys.stderr)
    elif len(argv) >= 3 and argv[0] == "report":
        top = int(argv[argv.index("--top") + 1]) if "--top" in argv else 15
        report(Path(argv[1]), argv[2], top)
    elif len(argv) >= 4 and argv[0] == "annotate":
        min_pct = float(argv[argv.index("--min") + 1]) if "--min" in argv else 1.0
        annotate(Path(argv[1]), argv[2], argv[3], min_pct)
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
