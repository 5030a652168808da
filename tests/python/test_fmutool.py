"""Both archives through a second, independent checker of the model description:
`fmutool -check` of the FMU Manipulation Toolbox (PyPI fmu-manipulation-toolbox). It
validates modelDescription.xml against the FMI 2.0 / 3.0 XSD schemas it ships ("FMU Generic
Conformity Checks") and checks the rules the schemas cannot express: unique names and value
references, causality / variability / initial combinations, start values, the model
structure ("FMU Semantic Checks").

Its output is one record a line, "LEVEL    | message"; every problem is logged at ERROR
level, and `-check` then exits with status 7 (ExitCode.CHECK_FAILED in its
cli/utils.py). Our archives must give status 0, only INFO records and both checks'
success lines; a copy of either with a corrupted model description must be refused, with
the error named, so that the passing case means something."""
import os
import re
import subprocess
import sys
import zipfile

import pytest

from conftest import fmu3_path, fmu_path

CHECK_FAILED = 7
RECORD = re.compile(r"^(DEBUG|INFO|WARNING|ERROR|CRITICAL)\s*\| (.*)$")
ANSI = re.compile(r"\x1b\[[0-9;]*m")


def fmutool():
    """The console script installed beside this interpreter (.venv/bin/fmutool)."""
    path = os.path.join(os.path.dirname(sys.executable), "fmutool")
    if not os.path.isfile(path):
        pytest.fail(f"{path} not found: pip install -r tests/python/requirements.txt")
    return path


def check(archive):
    """Runs `fmutool -input ARCHIVE -check`: its exit status and its records (level, message)."""
    out = subprocess.run([fmutool(), "-input", str(archive), "-check"],
                         capture_output=True, text=True, timeout=120)
    records = []
    for line in ANSI.sub("", out.stdout).splitlines():
        m = RECORD.match(line)
        assert m, f"unexpected line from fmutool: {line!r}\n{out.stdout}{out.stderr}"
        records.append((m.group(1), m.group(2).strip()))
    assert out.stderr.strip() == "", out.stderr
    return out.returncode, records


def archives():
    return {"2.0": fmu_path(), "3.0": fmu3_path()}


@pytest.fixture(params=["2.0", "3.0"])
def archive(request):
    path = archives()[request.param]
    if not os.path.isfile(path):
        pytest.fail(f"{path} not found: build both FMUs with `bash fmu/build.sh`")
    return request.param, path


def corrupted(archive, tmp_path, pattern, replacement):
    """A copy of ARCHIVE whose modelDescription.xml has PATTERN (a regular expression that
    must match exactly once) replaced; every other entry is copied unchanged."""
    out = tmp_path / os.path.basename(archive)
    with zipfile.ZipFile(archive) as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text, n = re.subn(pattern, replacement, data.decode("utf-8"))
                assert n == 1, f"{pattern!r} matched {n} times in {archive}"
                data = text.encode("utf-8")
            zout.writestr(item, data)
    return out


def test_fmutool_check_finds_nothing_in_either_archive(archive):
    version, path = archive
    status, records = check(path)
    assert status == 0, records
    assert [r for r in records if r[0] != "INFO"] == []
    messages = [m for _, m in records]
    assert f"READING Input='{path}'" in messages
    # Both checkers ran, and each reports success for this FMI version.
    assert "=> FMU Generic Conformity Checks" in messages
    assert "=> FMU Semantic Checks" in messages
    assert f"This FMU seems to be compliant with FMI-{version}." in messages
    assert f"No semantic error against the FMI-{version[0]} standard." in messages


def test_fmutool_check_refuses_a_model_description_the_schema_rejects(archive, tmp_path):
    """V's causality set to a value outside the schema's enumeration."""
    version, path = archive
    bad = corrupted(path, tmp_path, r'(<\w+ name="V" [^>]*causality=")input(")', r"\1sideways\2")
    status, records = check(bad)
    assert status == CHECK_FAILED, records
    # Reported by the schema check (the records between its heading and the next one),
    # naming the attribute and the value.
    messages = [m for _, m in records]
    first = messages.index("=> FMU Generic Conformity Checks")
    last = messages.index("=> FMU Semantic Checks")
    errors = [m for level, m in records[first:last] if level == "ERROR"]
    assert any("causality='sideways'" in m for m in errors), errors
    assert "This FMU does not validate with FMI standard." in errors
    assert f"This FMU seems to be compliant with FMI-{version}." not in messages


def test_fmutool_check_refuses_a_model_description_the_schema_accepts_but_the_standard_does_not(
        archive, tmp_path):
    """Fz renamed V: valid against the schema, but two variables with one name."""
    version, path = archive
    bad = corrupted(path, tmp_path, r'(<\w+ name=")Fz(")', r"\1V\2")
    status, records = check(bad)
    assert status == CHECK_FAILED, records
    messages = [m for _, m in records]
    assert f"This FMU seems to be compliant with FMI-{version}." in messages
    errors = [m for level, m in records if level == "ERROR"]
    assert any(m.startswith("Name 'V' is used by several variables") for m in errors), errors
    assert f"1 semantic error(s) against the FMI-{version[0]} standard." in errors
