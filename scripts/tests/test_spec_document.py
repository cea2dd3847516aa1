"""pytest for the Python client's reading of a spec reply's document (docs/protocol.md, "Spec
encoding"), without a server: the committed documents as the C++ server writes them
(tests/fuzz/seeds/spec_document, checked byte for byte by net_spec_document_test) parse into
the Spec the env code uses, every entry (a new one too) is an attribute, and a forged document
is one clear ValueError naming the entry, never a crash or an unbounded walk."""
import glob
import os
import sys
import types

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from armenv_client.client import MAX_SPEC_VALUES, PROTOCOL_VERSION, Spec  # noqa: E402
from armenv_client.client import served_env_differences  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SEEDS = sorted(glob.glob(os.path.join(ROOT, "tests", "fuzz", "seeds", "spec_document", "*.yaml")))


def reply(document):
    """(document text) => a spec reply carrying it, header as a server fills it (the fields
    the compiled module's Client.spec() gives)."""
    return types.SimpleNamespace(utime=1, protocol_version=PROTOCOL_VERSION, server_name="doc",
                                 num_envs=2, max_envs_per_request=2, incarnation_id=7,
                                 spec_hash=9, spec=document)


def seed(name):
    with open(os.path.join(ROOT, "tests", "fuzz", "seeds", "spec_document", name)) as f:
        return f.read()


def test_protocol_six():
    assert PROTOCOL_VERSION == 6


@pytest.mark.parametrize("path", SEEDS, ids=os.path.basename)
def test_committed_documents_parse_into_a_consistent_spec(path):
    with open(path) as f:
        s = Spec(reply(f.read()))
    assert s.obs_dim == len(s.obs_low) == len(s.obs_high) >= 1
    # the fields tile the observation in order
    offset = 0
    for row in s.observation:
        assert s.obs_fields[row["name"]] == (offset, len(row["low"]))
        offset += len(row["low"])
    assert offset == s.obs_dim
    assert s.action_dim == len(s.joint_names)
    for name, (ident, low, high) in s.modes.items():
        assert s.mode_dims[name] == len(low) == len(high) and np.all(low <= high)
    for name in s.reset_options:
        low, high = s.reset_option_ranges[name]
        assert low <= high and s.reset_option_units[name]


def test_the_paper_arm_document_has_its_declared_entries():
    s = Spec(reply(seed("paper_arm5_reach.yaml")))
    assert s.task == "reach" and s.model_name
    assert {"qpos", "qvel", "ee_pos", "target"} <= set(s.obs_fields)
    assert s.reset_options[:3] == ["target_x", "target_y", "target_z"]
    assert s.reset_option_units["target_x"] == "m"
    assert all(("q_" + j) in s.reset_option_ranges for j in s.joint_names)
    assert s.goal_achieved_field == "ee_pos" and s.goal_size == 3
    assert np.isinf(s.obs_high[s.obs_fields["qvel"][0]])


def test_an_entry_the_client_has_no_code_for_is_an_attribute():
    text = seed("toy.yaml") + "contact_sensors: [\"left\", \"right\"]\n"
    s = Spec(reply(text))
    assert s.contact_sensors == ["left", "right"]
    assert s.document["contact_sensors"] == ["left", "right"]


def forged(change):
    return change(seed("toy.yaml"))


@pytest.mark.parametrize("change,names", [
    (lambda d: "", "not a map"),
    (lambda d: "[1, 2]", "not a map"),
    (lambda d: "task: [1, 2\nmodes: {", "not YAML"),
    (lambda d: "[" * 20000 + "]" * 20000, "spec document"),
    (lambda d: d.replace("task:", "tusk:"), "task: missing"),
    (lambda d: d.replace("physics_timestep: ", "physics_timestep: \"fast\" #"),
     "physics_timestep: is not a number"),
    (lambda d: d.replace("joint_names: ", "joint_names: {a: 1} #"), "joint_names: is not a list"),
    (lambda d: d.replace("{id: ", "{id: true, x: "), "modes[0].id: is not a 32-bit integer"),
    (lambda d: d.replace("position_limited: [1", "position_limited: [2"), "position_limited"),
    (lambda d: d.replace("modes:", "modes: []\nold_modes:"), "no action mode"),
], ids=["empty", "list", "not yaml", "deep", "missing", "text number", "map list", "bool id",
        "flag 2", "no modes"])
def test_forged_documents_are_one_clear_value_error(change, names):
    with pytest.raises(ValueError) as e:
        Spec(reply(forged(change)))
    text = str(e.value)
    assert text.startswith("spec document") and names in text and "\n" not in text, text


def test_an_alias_bomb_is_refused_by_the_value_budget():
    row = "  - {id: 1, name: \"x\", unit: \"\", low: *a, high: *a}\n"
    bomb = ("modes:\n  - {id: 1, name: \"x\", unit: \"\", low: &a [" +
            ",".join(["1.0"] * 200) + "], high: *a}\n" + row * 600)
    d = seed("toy.yaml")
    text = d[:d.index("modes:")] + bomb + d[d.index("ee_step:"):]
    assert len(text) < 60000 and 600 * 2 * 200 > MAX_SPEC_VALUES
    with pytest.raises(ValueError, match="more than %d values" % MAX_SPEC_VALUES):
        Spec(reply(text))


def test_served_env_differences_name_the_entry():
    a = Spec(reply(seed("toy.yaml")))
    b = Spec(reply(seed("toy.yaml").replace("task: \"none\"", "task: \"reach\"")))
    # the C++ pool's rule (net::ServedEnvDifferences), one for both languages
    assert served_env_differences(a, Spec(reply(seed("toy.yaml")))) == ""
    assert served_env_differences(a, b) == "task: none vs reach"
