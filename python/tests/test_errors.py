"""Error paths: gearvib's messages (file, line, key) arrive as GearvibError."""

import pytest

import gearvib


def test_bad_file_names_file_line_and_key(tmp_path, reference_path):
    text = reference_path.read_text().replace("backlash = 12e-6", "backlash = -12e-6", 1)
    assert text != reference_path.read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    line = next(i for i, l in enumerate(text.splitlines(), 1) if l.startswith("backlash = -12e-6"))
    with pytest.raises(gearvib.GearvibError) as e:
        gearvib.load(bad)
    message = str(e.value)
    assert f"{bad}:{line}:" in message
    assert "backlash" in message


def test_syntax_error_from_text_names_line():
    with pytest.raises(gearvib.GearvibError) as e:
        gearvib.Model.from_toml("[operating]\nspeed_rpm = = 3\n", name="inline.toml")
    assert "inline.toml:2:" in str(e.value)


def test_missing_file():
    with pytest.raises(gearvib.GearvibError, match="cannot read model file"):
        gearvib.load("/nonexistent/model.toml")


def test_unknown_key_in_set_leaves_model_unchanged(reference_path):
    model = gearvib.load(reference_path)
    before = model.to_toml()
    with pytest.raises(gearvib.GearvibError) as e:
        model.set("mesh.G1.nonsense", 1.0)
    assert "nonsense" in str(e.value) and "backlash" in str(e.value)  # names the keys it has
    with pytest.raises(gearvib.GearvibError, match="mesh.G9|G9"):
        model.set("mesh.G9.backlash", 1e-5)
    assert model.to_toml() == before and model.sets == []


def test_invalid_value_in_set_is_validated_as_in_file(reference_path):
    model = gearvib.load(reference_path)
    with pytest.raises(gearvib.GearvibError) as e:
        model.set("mesh.G1.backlash", -1.0)
    message = str(e.value)
    assert f"{reference_path}:" in message and "backlash" in message and "non-negative" in message


def test_refused_option_raises():
    model = gearvib.load(__import__("pathlib").Path(__file__).resolve().parents[2] / "examples" / "reference-gearbox.toml")
    with pytest.raises(gearvib.GearvibError, match="--rpm must be positive"):
        model.simulate(rpm=-5, t_end=0.001)
    with pytest.raises(gearvib.GearvibError, match="equally spaced"):
        model.sweep("rpm", [2000.0, 2100.0, 2400.0])
    # A map's axes: (parameter, values), and the command's own refusals (before any work).
    with pytest.raises(gearvib.GearvibError, match=r"x must be \(parameter, values\)"):
        model.map(2000.0, ("load", (0.02, 0.04, 3)))
    with pytest.raises(gearvib.GearvibError, match="at least 1 point"):
        model.map(("rpm", (2000, 2400, 0)), ("load", (0.02, 0.04, 3)))
    with pytest.raises(gearvib.GearvibError, match="both `rpm`"):
        model.map(("rpm", (2000, 2400, 2)), ("rpm", (1000, 1400, 2)))


def test_set_and_to_toml_round_trip(reference_path):
    model = gearvib.load(reference_path).set("mesh.G1.backlash", 1.2e-5).set("operating.speed_rpm", 2100)
    again = gearvib.Model.from_toml(model.to_toml())
    assert again.to_toml(canonical=True) == model.to_toml(canonical=True)
    assert model.sets == [("mesh.G1.backlash", 1.2e-5), ("operating.speed_rpm", 2100.0)]
    assert "mesh.G1.backlash" in model.keys()


def test_model_runs_what_was_loaded_even_if_the_file_changes(tmp_path, reference_path):
    path = tmp_path / "m.toml"
    path.write_text(reference_path.read_text())
    model = gearvib.load(path)
    before = model.simulate(t_end=0.002)
    path.write_text(reference_path.read_text().replace("backlash = 12e-6", "backlash = 30e-6"))
    after = model.simulate(t_end=0.002)
    assert after.time_courses.to_numpy().tobytes() == before.time_courses.to_numpy().tobytes()
    assert after.summary["results"]["meshes"][0]["backlash_m"] == 12e-6
