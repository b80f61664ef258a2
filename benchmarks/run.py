"""Run every benchmark and print their tables.

    python benchmarks/run.py [--quick] [--anchor /path/to/md2d]

``--anchor`` is passed to bench_speed.py (the issue-12 goal table beside the anchor code).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import bench_driven
import bench_engine
import bench_meanfield
import bench_particles
import bench_queue
import bench_run
import bench_speed

if __name__ == "__main__":
    argv = sys.argv[1:]
    quick = "--quick" in argv
    anchor = argv[argv.index("--anchor") + 1 :][:1] if "--anchor" in argv else []
    print("## event-driven engine (periodic box, no heating)")
    bench_engine.main(["--quick"] if quick else [])
    print("\n## event queue alone (root walk and two updates per event)")
    bench_queue.main(["--sizes", "1e3,1e4"] if quick else [])
    print("\n## driven runs")
    bench_driven.main()
    print("\n## particle models (elastic, periodic, N = 10^4)")
    bench_particles.main(["--per-disk", "5"] if quick else [])
    print("\n## granulargas run against the bare engine")
    bench_run.main(["--per-disk", "5", "15", "--repeat", "1"] if quick else [])
    print("\n## mean-field model")
    bench_meanfield.main(["--quick"] if quick else [])
    print("\n## speed goals of issue 12 (side by side with the anchor when given)")
    bench_speed.main((["--quick"] if quick else []) + (["--anchor", *anchor] if anchor else []))
