"""One status and mode vocabulary end to end: base/vocab's C++ enums, the .lcm constants and the
Python client's tables number and name every status code and action mode alike.

Reads base/vocab/status.h and action_mode.h (the enumerators and the name functions' strings),
lcm_types/batch_reply_t.lcm and step_request_t.lcm (the STATUS_* / MODE_* constants) and
armenv_client.client's STATUS_NAMES / MODE_NAMES (the compiled module's, from base/vocab's name
functions, so the build's python/ folder must exist: ARMENV_BUILD_DIR or ./build).
"""
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "scripts"))

from armenv_client import client  # noqa: E402


def read(path):
    with open(os.path.join(ROOT, path), encoding="utf-8") as f:
        return f.read()


def camel_to_upper(name):
    """kInvalidArgument => INVALID_ARGUMENT"""
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name[1:]).upper()


def cpp_enum(path, enum):
    """(header, enum name) => {number: enumerator in UPPER_CASE}, e.g. {3: "INVALID_ARGUMENT"}."""
    text = read(path)
    body = re.search(r"enum class %s : int8_t \{(.*?)\};" % enum, text, re.S)
    assert body, "%s: no enum class %s" % (path, enum)
    values = re.findall(r"^\s*(k\w+) = (\d+),", body.group(1), re.M)
    assert values, "%s: %s has no enumerators" % (path, enum)
    return {int(v): camel_to_upper(k) for k, v in values}


def cpp_names(path, function, enum):
    """(header, name function, enum) => {enumerator in UPPER_CASE: the string it returns}."""
    text = read(path)
    body = text[text.index(function):]
    body = body[:body.index("\n}\n")]
    cases = re.findall(r"case %s::(k\w+):\s*return \"([^\"]+)\";" % enum, body)
    assert cases, "%s: %s returns no names" % (path, function)
    return {camel_to_upper(k): name for k, name in cases}


def lcm_constants(path, prefix):
    """(.lcm file, prefix) => {number: name after the prefix}, e.g. {3: "INVALID_ARGUMENT"}."""
    found = re.findall(r"const int8_t %s(\w+) = (\d+);" % prefix, read(path))
    assert found, "%s: no %s constants" % (path, prefix)
    return {int(v): k for k, v in found}


def test_status_codes_agree():
    cpp = cpp_enum("base/vocab/status.h", "StatusCode")
    names = cpp_names("base/vocab/status.h", "StatusCodeName", "StatusCode")
    wire = lcm_constants("lcm_types/batch_reply_t.lcm", "STATUS_")
    assert cpp == wire
    # the name the C++ side prints is the enumerator's, as the wire spells it
    assert {n: names[e] for n, e in cpp.items()} == wire
    assert client.STATUS_NAMES == wire


def test_action_modes_agree():
    cpp = cpp_enum("base/vocab/action_mode.h", "ActionMode")
    names = cpp_names("base/vocab/action_mode.h", "ActionModeName", "ActionMode")
    wire = lcm_constants("lcm_types/step_request_t.lcm", "MODE_")
    assert cpp == wire
    spelled = {n: e.lower() for n, e in wire.items()}
    assert {n: names[e] for n, e in cpp.items()} == spelled
    assert client.MODE_NAMES == spelled
