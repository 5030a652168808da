"""AddressSanitizer, UndefinedBehaviorSanitizer and LeakSanitizer on the C masters of both
standards (tests/c/master.c, tests/c/master3.c) loading the FMU's Linux library, for every
tyre model: the whole run each master makes (1000 steps, the FMU state serialized,
restored and replayed, the bad inputs refused, and master3's early returns at the work
ceiling), with no report. The library is Rust and built without instrumentation: what the
sanitizers watch is the memory that crosses the C API (every buffer the master passes and
reads back, every allocation either side makes and frees, leaks at exit). A canary first:
the same flags on a deliberate heap overflow and a leak must report, so that a silent run
means something."""
import os
import subprocess
import zipfile

import pytest

from conftest import ROOT, TYRE_CODES, fmpy_headers

FLAGS = ["-std=c99", "-g", "-O1", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
         "-fno-sanitize-recover=all"]
ENV = {**os.environ, "ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1",
       "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
REPORTS = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:")


def compile_c(source, exe, extra=()):
    subprocess.run(["cc", *FLAGS, *extra, source, "-o", exe, "-D_POSIX_C_SOURCE=200809L",
                    "-ldl", "-lm"], check=True)
    return exe


def test_the_sanitizers_report_a_heap_overflow_and_a_leak(tmp_path):
    source = tmp_path / "canary.c"
    source.write_text("#include <stdlib.h>\n"
                      "int main(int argc, char **argv) {\n"
                      "    (void)argv;\n"
                      "    char *p = malloc(8);\n"
                      "    if (argc > 1) p[8] = 1;\n"
                      "    p = malloc(77);\n"
                      "    p[0] = 0;\n"
                      "    return p[0];\n"
                      "}\n")
    exe = compile_c(str(source), str(tmp_path / "canary"))
    overflow = subprocess.run([exe, "overflow"], capture_output=True, text=True, env=ENV)
    # UBSan's object-size check or ASan's shadow memory, whichever sees it first.
    assert overflow.returncode != 0
    assert "heap-buffer-overflow" in overflow.stderr or "runtime error: store" in overflow.stderr
    leak = subprocess.run([exe], capture_output=True, text=True, env=ENV)
    assert leak.returncode != 0 and "ERROR: LeakSanitizer" in leak.stderr


@pytest.fixture(scope="module")
def libraries(tmp_path_factory):
    """The Linux library of each archive with its GUID / instantiation token."""
    d = tmp_path_factory.mktemp("sanitized")
    out = {}
    for name, archive, entry, key in [
        ("master", "NoseGearShimmy.fmu", "binaries/linux64/NoseGearShimmy.so", 'guid="'),
        ("master3", "NoseGearShimmy-fmi3.fmu", "binaries/x86_64-linux/NoseGearShimmy.so",
         'instantiationToken="'),
    ]:
        path = os.path.join(ROOT, "fmu", archive)
        if not os.path.isfile(path):
            pytest.fail(f"{path} not found: build the FMUs with `bash fmu/build.sh`")
        with zipfile.ZipFile(path) as z:
            library = d / name / "NoseGearShimmy.so"
            library.parent.mkdir()
            library.write_bytes(z.read(entry))
            md = z.read("modelDescription.xml").decode()
        token = md.split(key, 1)[1].split('"', 1)[0]
        exe = compile_c(os.path.join(ROOT, "tests", "c", name + ".c"), str(d / (name + "-asan")),
                        ["-Wall", "-Wextra", "-Werror", "-I", fmpy_headers()])
        out[name] = (exe, str(library), token)
    return out


@pytest.mark.parametrize("tyre", TYRE_CODES)
@pytest.mark.parametrize("master", ["master", "master3"])
def test_the_c_masters_run_clean_under_the_sanitizers(libraries, master, tyre):
    exe, library, token = libraries[master]
    run = subprocess.run([exe, library, token, str(tyre), "30", "1", "0.001"],
                         capture_output=True, text=True, env=ENV, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    assert run.stdout.strip().endswith("OK")
    assert not [r for r in REPORTS if r in run.stderr], run.stderr[-3000:]
