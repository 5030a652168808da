"""Packs the taxi co-simulation into an SSP archive (a zip): SystemStructure.ssd at the
root, the parameter set and the two FMUs under resources/, where the .ssd names them.

    python examples/taxi/make_ssp.py OUT.ssp [--gear GEAR.fmu] [--aircraft AIRCRAFT.fmu]

Defaults: fmu/NoseGearShimmy.fmu and $CARGO_TARGET_DIR/aircraft-fmu/TaxiingAircraft.fmu
(target/ without CARGO_TARGET_DIR), the FMI 2.0 archives. The FMI 3.0 ones
(NoseGearShimmy-fmi3.fmu, TaxiingAircraft-fmi3.fmu) go in the same way: the .ssd names
the FMUs by their role (resources/gear.fmu, resources/aircraft.fmu), not by their
standard. Uses only the standard library."""
import argparse
import os
import sys
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

SSD = "SystemStructure.ssd"
PARAMETER_SETS = ["taxi-aircraft.ssv", "taxi-gear.ssv"]


def default_fmus(fmi="2.0"):
    """The gear and the aircraft archives `bash fmu/build.sh` writes."""
    suffix = "" if fmi == "2.0" else "-fmi3"
    return (os.path.join(ROOT, "fmu", f"NoseGearShimmy{suffix}.fmu"),
            os.path.join(ROOT, "fmu", f"TaxiingAircraft{suffix}.fmu"))


def make_ssp(path, gear_fmu, aircraft_fmu, source_dir=HERE):
    """Writes the SSP archive to `path` from the .ssd and .ssv files in `source_dir` and the
    two FMUs; returns `path`. The entries are stored in a fixed order with a fixed date,
    so the same inputs give the same bytes."""
    entries = [(SSD, os.path.join(source_dir, SSD))]
    entries += [("resources/" + name, os.path.join(source_dir, name)) for name in PARAMETER_SETS]
    entries += [("resources/aircraft.fmu", aircraft_fmu), ("resources/gear.fmu", gear_fmu)]
    for _, source in entries:
        if not os.path.isfile(source):
            raise FileNotFoundError(source)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for name, source in entries:
            with open(source, "rb") as f:
                data = f.read()
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            z.writestr(info, data)
    return path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="the .ssp to write")
    parser.add_argument("--fmi", choices=["2.0", "3.0"], default="2.0",
                        help="which of the repository's archives are the defaults (2.0)")
    parser.add_argument("--gear", help="the nose gear FMU")
    parser.add_argument("--aircraft", help="the aircraft FMU")
    args = parser.parse_args(argv)
    gear, aircraft = default_fmus(args.fmi)
    make_ssp(args.out, args.gear or gear, args.aircraft or aircraft)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
