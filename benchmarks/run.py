"""Run every benchmark and print their tables: ``python benchmarks/run.py [--quick]``."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import bench_driven
import bench_engine
import bench_meanfield
import bench_particles
import bench_run

if __name__ == "__main__":
    quick = "--quick" in sys.argv[1:]
    print("## event-driven engine (periodic box, no heating)")
    bench_engine.main(["--quick"] if quick else [])
    print("\n## driven runs")
    bench_driven.main()
    print("\n## particle models (elastic, periodic, N = 10^4)")
    bench_particles.main(["--per-disk", "5"] if quick else [])
    print("\n## granulargas run against the bare engine")
    bench_run.main(["--per-disk", "5", "15", "--repeat", "1"] if quick else [])
    print("\n## mean-field model")
    bench_meanfield.main(["--quick"] if quick else [])
