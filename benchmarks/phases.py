"""The --phases option of the step benchmarks (bench_pour, bench_beds, bench_settled,
bench_scaling): Simulation.phase_timings."""
import argparse


def add_phases_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--phases", action="store_true",
                        help="split every step into its kernel calls to time each phase "
                        "(slower); by default one rank runs the steps between two rebuilds "
                        "in one call, booked as forces")
