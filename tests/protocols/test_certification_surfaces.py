"""Certification on 2-D surfaces: macrotexture read by each run's laser
footprint along its own wandering path, the start trigger and the distance
error, a reference profiler, sections by target IRI, and the field's
pattern (spot lasers fail on open-graded asphalt and tined concrete, line
lasers do not)."""

import dataclasses
import itertools
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import tomllib

import rpms
from rpms.protocols.certification import (DEFAULT_SURFACES, VARIATION_KEYS, Certification, _road_spec,
                                          certify, device_profiles)
from rpms.protocols.reference import ReferenceProfiler
from rpms.roads.surface import Surface
from rpms.sensors.datasheets import preset
from tests.golden import OTHER_HOST_ATOL, OTHER_HOST_RTOL, SAME_KERNELS_AS_WRITER

DATA = Path(__file__).resolve().parents[1] / "data"
EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "certify.toml"
SPOT = preset("mems_point")  # a single-spot triangulation laser at 4 kHz
LINE = SPOT.replace(laser=dataclasses.replace(SPOT.laser, line_length_m=0.1))  # the same with a 100 mm line
COLUMNS = ["device", "speed_kmh", "repeatability_pct", "accuracy_pct", "accuracy_min_pct", "iri_m_per_km",
           "iri_repeatability_pct", "iri_bias_pct", "passed"]


# ------------------------------------------------------------ nothing varying is the fixed section
@pytest.mark.parametrize("name", ["paper", "mems_point"])
def test_nothing_varying_on_a_smooth_road_against_the_true_one_is_the_fixed_section_bit_for_bit(name):
    # The goldens are the devices table of the single-path certification as
    # it was before surfaces, wander and reference profilers existed: the
    # example's paper sensors (12 devices x 3 runs at 40 and 80 km/h on 60 m
    # of class C, seed 0), and the mems_point preset on class B (road seed
    # 3, seed 5). Every figure must come back to the last bit on a host like
    # the one that wrote them, and to tests.golden's tolerances elsewhere.
    data = tomllib.loads(EXAMPLE.read_text())
    data["certification"].update(devices=12, repeat_runs=3, speeds_kmh=[40.0, 80.0], section_length_m=60.0)
    base = Certification.from_dict(data)
    cfg = Certification.single_path(**{f.name: getattr(base, f.name) for f in dataclasses.fields(base)
                                       if f.name not in ("surfaces", "reference", *VARIATION_KEYS)})
    if name == "mems_point":
        cfg = cfg.replace(sensors=SPOT, surfaces=(Surface(road_class="B", seed=3),), seed=5)
    got = certify(cfg, progress=False, threads=2).devices[COLUMNS]
    want = pd.read_csv(DATA / f"certify_before_surfaces_{name}.csv")
    exact = {"check_exact": True} if SAME_KERNELS_AS_WRITER else {"rtol": OTHER_HOST_RTOL, "atol": OTHER_HOST_ATOL}
    pd.testing.assert_frame_equal(got.reset_index(drop=True), want, check_dtype=False, **exact)


# ------------------------------------------------------------ what wander does
def _certify(surface: Surface, sensors=SPOT, **changes):
    cfg = Certification(surfaces=(surface,), speeds_kmh=(80.0,), devices=4, repeat_runs=4, sensors=sensors,
                        section_length_m=60.0, **{"trigger_sd_m": 0.0, "dmi_error_sd": 0.0, "speed_sd_kmh": 0.0,
                                                  **changes})
    return certify(cfg, progress=False, threads=2).devices


def test_repeatability_falls_with_wander_on_a_textured_surface_and_not_on_a_smooth_one():
    textured, smooth = Surface(texture="open_graded", iri_m_per_km=1.5), Surface(iri_m_per_km=1.5)
    rep = {(s.label, w): _certify(s, wander_sd_m=w, weave_sd_m=0.0).repeatability_pct.median()
           for s in (textured, smooth) for w in (0.0, 0.002, 0.05)}
    # On texture: the same path every run repeats exactly what the laser
    # read (its sensors' noise only); a few mm apart the pores differ.
    assert rep["open_graded", 0.0] > 99.0
    assert rep["open_graded", 0.05] < rep["open_graded", 0.002] < rep["open_graded", 0.0] - 5
    # Smooth: the long waves are the nominal path's, so wander changes nothing.
    assert rep["smooth", 0.05] == pytest.approx(rep["smooth", 0.0], abs=1e-9)


def test_a_line_laser_averages_the_texture_a_spot_reads():
    open_graded = Surface(texture="open_graded", iri_m_per_km=1.0)
    spot, line = _certify(open_graded), _certify(open_graded, sensors=LINE)
    assert line.accuracy_pct.median() > spot.accuracy_pct.median() + 10
    assert line.repeatability_pct.median() > spot.repeatability_pct.median() + 10


def test_a_spot_on_longitudinal_tines_reads_the_grooves_as_it_weaves():
    # With no weave and no offset the spot stays on its line of the tines
    # every run; a weave of a few cm crosses grooves 19 mm apart over metres.
    tines = Surface(texture="tined_longitudinal", iri_m_per_km=1.0)
    still = _certify(tines, wander_sd_m=0.0, weave_sd_m=0.0)
    weaving = _certify(tines, wander_sd_m=0.0, weave_sd_m=0.02)
    assert still.repeatability_pct.median() > 99
    assert weaving.repeatability_pct.median() < 80
    assert weaving.iri_bias_pct.median() > 20  # the groove edges read as roughness


def test_each_term_of_the_variation_changes_the_runs_only_when_it_is_on():
    smooth = dict(surfaces=(Surface(road_class="B"),), speeds_kmh=(60.0,), devices=2, repeat_runs=3,
                  section_length_m=60.0, sensors=rpms.Sensors.paper(), reference="true")
    off = Certification.single_path(**smooth)
    base = certify(off, progress=False).devices
    for key in ("trigger_sd_m", "dmi_error_sd", "speed_sd_kmh"):
        on = certify(off.replace(**{key: VARIATION_KEYS[key][0] * 5}), progress=False).devices
        assert not np.array_equal(on.accuracy_pct, base.accuracy_pct), key
    # A trigger error is absorbed by the lag search: accuracy barely moves.
    trig = certify(off.replace(trigger_sd_m=0.05), progress=False).devices
    assert (abs(trig.accuracy_pct - base.accuracy_pct) < 1.0).all()


def test_results_are_identical_for_any_thread_count_and_chunking_on_a_wandering_textured_run():
    cfg = Certification(surfaces=(Surface(texture="dense_graded", iri_m_per_km=1.0),), speeds_kmh=(50.0, 90.0),
                        devices=5, repeat_runs=3, section_length_m=40.0, sensors=SPOT)
    [(core, _)] = cfg.engine()
    one = core.run_devices(0, 5, 1)
    parts = [core.run_devices(0, 2, 2), core.run_devices(2, 5, 1)]
    for key, col in one.items():
        np.testing.assert_array_equal(np.concatenate([p[key] for p in parts]), col, err_msg=key)


def test_device_profiles_are_the_runs_the_certification_scores_on_each_surface():
    cfg = Certification(speeds_kmh=(60.0,), devices=2, repeat_runs=3, section_length_m=40.0, sensors=SPOT)
    table = certify(cfg, progress=False).devices
    for i, surface in enumerate(cfg.surfaces):
        runs, refs = device_profiles(cfg, 1, surface=i)
        # Trigger errors start the runs' records apart: compare the samples both have.
        pairs = [rpms.certification_correlation(a.elevation[:n], b.elevation[:n], cfg.algorithm.dx,
                                                max_lag_m=cfg.max_lag_m)
                 for a, b in itertools.combinations(runs[0], 2) for n in [min(a.elevation.size, b.elevation.size)]]
        row = table[(table.surface == surface.label) & (table.device == 1)].iloc[0]
        assert row.repeatability_pct == pytest.approx(np.mean(pairs), abs=1e-9)


# ------------------------------------------------------------ the sections
def test_a_section_given_by_its_iri_has_that_iri_along_the_nominal_path():
    for target in (1.0, 2.5):
        road = _road_spec(Surface(iri_m_per_km=target, seed=4)).build(170.0, 161.0)
        got = rpms.iri((road.distance[:16101], road.elevation[:16101])).iri
        assert got == pytest.approx(target, rel=1e-9)


def test_the_default_certification_runs_a_smooth_and_a_medium_section():
    labels = [(s.label, s.target_iri) for s in DEFAULT_SURFACES]
    assert labels == [("smooth", 1.0), ("medium", 2.5)]
    assert Certification().reference == "profiler"


def test_the_reference_profiler_is_exact_at_its_chords_but_for_its_slope_noise():
    d = np.arange(0, 20.0001, 0.01)
    z = 0.003 * np.sin(2 * np.pi * d / 3.0)
    exact = ReferenceProfiler(slope_noise_rad=0.0).measure(d, z)
    chords = np.arange(0, d.size, 25)
    np.testing.assert_allclose(exact[chords], z[chords], atol=1e-15)
    noisy = ReferenceProfiler().measure(d, z, seed=3)
    walk = noisy[chords] - z[chords]
    # A random walk of 1e-4 rad x 0.25 m per chord: after 80 chords about
    # 2.2e-4 m; each chord's step has the chord times the slope's sd.
    assert np.std(np.diff(walk)) == pytest.approx(0.25 * 1e-4, rel=0.3)
    np.testing.assert_array_equal(noisy, ReferenceProfiler().measure(d, z, seed=3))


# ------------------------------------------------------------ the file
def test_surfaces_variation_and_reference_round_trip_through_toml(tmp_path):
    cfg = Certification(surfaces=(Surface(texture="open_graded", mpd_m=2.0e-3, iri_m_per_km=1.2, seed=2, name="ogfc"),
                                  Surface(road_class="B", seed=5),
                                  Surface(crg_file=str(DATA / "opencrg" / "belgian_block.crg"))),
                        wander_sd_m=0.03, weave_sd_m=0.01, weave_wavelength_m=50.0, trigger_sd_m=0.01,
                        dmi_error_sd=0.001, reference_profiler=ReferenceProfiler(chord_m=0.3, slope_noise_rad=2e-4),
                        sensors=LINE)
    cfg.to_toml(tmp_path / "c.toml")
    assert Certification.from_toml(tmp_path / "c.toml") == cfg
    one = Certification.from_dict({"surface": {"texture": "tined_longitudinal", "iri_m_per_km": 1.0}})
    assert [s.texture for s in one.surfaces] == ["tined_longitudinal"]


@pytest.mark.parametrize(("data", "message"), [
    ({"certification": {"road_class": "C"}}, r"^certification.road_class: .*\[surface\] road_class = 'C'"),
    ({"certification": {"road_seed": 2}}, r"^certification.road_seed: .*\[surface\] seed = 2"),
    ({"surface": {"texture": "porous"}}, r"^surface.texture: 'porous' is not a surface type; known types: dense_graded"),
    ({"surface": {"texture": "open_graded", "mpd_m": 1.8}}, r"^surface.mpd_m: .*a figure in mm"),
    ({"surface": {"mpd_m": 0.001}}, r"^surface.mpd_m: is given without a texture"),
    ({"surface": {"iri_m_per_km": 100.0}}, r"^surface.iri_m_per_km: .*in/mi"),
    ({"surface": [{"texture": "open_graded"}, {"iri_m_per_km": -1.0}]}, r"^surface\[1\].iri_m_per_km: "),
    ({"surface": {"txture": "open_graded"}}, r"^surface.txture: "),
    ({"certification": {"wander_sd_m": -0.1}}, r"^certification.wander_sd_m: "),
    ({"certification": {"reference": "walking"}}, r"^certification.reference: "),
    ({"reference": {"profiler": {"chord_m": 25.0}}}, r"^reference.profiler.chord_m: "),
    ({"laser": {"line_length_m": 100.0}}, r"^laser.line_length_m: "),
])
def test_a_bad_surface_or_variation_is_refused_naming_the_key(data, message):
    with pytest.raises((ValueError, TypeError), match=message):
        Certification.from_dict(data)


# ------------------------------------------------------------ the field's pattern
@pytest.fixture(scope="module")
def field_pattern():
    """A single-spot-laser preset and the same with a 100 mm line, 200 devices
    x 5 runs at 80 km/h on smooth sections (IRI 1.0 m/km) of dense- and
    open-graded asphalt, every default of the protocol as documented."""
    def run(sensors, texture):
        cfg = Certification(surfaces=(Surface(texture=texture, iri_m_per_km=1.0),), speeds_kmh=(80.0,),
                            devices=200, repeat_runs=5, sensors=sensors)
        return certify(cfg, progress=False, threads=2).summary.iloc[0]

    return {(name, texture): run(sensors, texture) for name, sensors in (("spot", SPOT), ("line", LINE))
            for texture in ("dense_graded", "open_graded")}


def test_spot_lasers_certify_on_dense_graded_and_fail_on_open_graded_asphalt(field_pattern):
    # Florida DOT's eight single-spot profilers: about 95 % on dense-graded,
    # about 64 % on open-graded (Nazef and Mraz, RPUG 2013).
    assert field_pattern["spot", "dense_graded"].accuracy_pct_p50 >= 92.0
    assert field_pattern["spot", "open_graded"].accuracy_pct_p50 <= 80.0
    assert field_pattern["spot", "open_graded"].pass_probability <= 0.2


def test_a_line_laser_certifies_on_open_graded_asphalt(field_pattern):
    assert field_pattern["line", "open_graded"].accuracy_pct_p50 >= 90.0
    assert field_pattern["line", "open_graded"].pass_probability >= 0.8


# ------------------------------------------------------------ the docs' tables
DOC = (Path(__file__).resolve().parents[2] / "docs" / "certification.md").read_text()


def test_the_certification_page_lists_the_surface_types_as_the_core_does():
    import scipy.stats

    from rpms import _core
    from rpms.roads.surface import kinds

    rows = re.findall(r"^\| `(\w+)` \| ([\d.]+) \| ([\d.]+) to ([\d.]+) \| ([\d.]+) \| (-?[\d.]+) \|$", DOC, re.M)
    assert [r[0] for r in rows] == list(kinds())
    for name, mpd, lo, hi, iri, skew in rows:
        k = kinds()[name]
        assert (float(mpd), float(lo), float(hi)) == pytest.approx((1e3 * k["mpd_m"], *(1e3 * v for v in k["mpd_range_m"])))
        assert float(iri) == k["iri_new_m_per_km"]
        heights = np.asarray(_core.surface_raster(name, None, 0, 0.0, 0.0, 0.25e-3, 4000, 400)).ravel()
        assert float(skew) == pytest.approx(scipy.stats.skew(heights), abs=0.051), name


def test_the_certification_page_lists_what_varies_as_the_code_does():
    rows = re.findall(r"^\| `(\w+)` \| ([\d.e-]+) \| ([^|]+) \|$", DOC, re.M)
    assert [(k, float(d), why) for k, d, why in rows] == [(k, d, why) for k, (d, _, why) in VARIATION_KEYS.items()]
    assert {k: getattr(Certification(), k) for k in VARIATION_KEYS} == {k: d for k, (d, _, _) in VARIATION_KEYS.items()}


# ------------------------------------------------------------ studies read the same surfaces
def test_a_study_road_of_a_surface_type_is_read_through_each_lasers_footprint():
    from rpms.study import RoadSpec, Study, run_study

    def rms_mm(sensors, texture):
        road = RoadSpec(road_class="A", seed=2, iri_m_per_km=1.5, texture=texture)
        study = Study(roads=(road,), speeds_kmh=(60.0,), draws=3, length=40.0, sensors=sensors, seed=1)
        return run_study(study, progress=False).runs.rms_error_mm.median()

    smooth, spot, line = rms_mm(SPOT, None), rms_mm(SPOT, "open_graded"), rms_mm(LINE, "open_graded")
    # The spot reads the pores into the profile; the line averages most of them away.
    assert spot > 5 * smooth and spot > 3 * line
    # Lost returns belong to wandering certification runs, not to a study's one line.
    lossy = SPOT.replace(laser=dataclasses.replace(SPOT.laser, loss_depth_m=0.002))
    with pytest.raises(ValueError, match="^laser.loss_depth_m: "):
        rms_mm(lossy, "open_graded")


# ------------------------------------------------------------ a measured surface
def _crg(path: Path, elevation: np.ndarray, across) -> Path:
    """A binary OpenCRG file (#:KRBI, big-endian floats) of 1 cm cross
    sections from u = 0, long sections every 1 cm over v = -0.3 to 0.3 m:
    the heights ``elevation[k] + across(u_k, v)``."""
    u = np.arange(elevation.size) * 0.01
    v = np.round(np.arange(-30, 31) * 0.01, 10)
    z = elevation[:, None] + across(u[:, None], v[None, :])
    head = ["$ROAD_CRG", f"REFERENCE_LINE_START_U = 0.0", f"REFERENCE_LINE_END_U = {u[-1]:.2f}",
            "REFERENCE_LINE_INCREMENT = 0.01", "LONG_SECTION_V_RIGHT = -0.3", "LONG_SECTION_V_LEFT = 0.3",
            "LONG_SECTION_V_INCREMENT = 0.01", "$", "$KD_DEFINITION", "#:KRBI", f"U:reference line u,m,0.0,0.01",
            *(f"D:long section {k + 1},m" for k in range(v.size)), "$", "$" * 72]
    path.write_bytes(("\n".join(head) + "\n").encode() + z.astype(">f4").tobytes())
    return path


def test_a_measured_surface_is_read_across_the_wheel_path_from_its_file(tmp_path):
    # A road whose height across varies as a 0.1 m sine (times a 1.7 m one
    # along): on its reference line the laser reads the profile alone; off it
    # a spot reads the sine, which a 100 mm line averages away.
    road = rpms.Road.iso8608("B", length=80.0, seed=3)
    def across(u, v):
        return 0.002 * np.sin(2 * np.pi * v / 0.1) * np.sin(2 * np.pi * u / 1.7)

    crg = _crg(tmp_path / "measured.crg", road.elevation, across)
    flat = _crg(tmp_path / "flat.crg", road.elevation, lambda u, v: 0.0 * u * v)
    base = dict(speeds_kmh=(60.0,), devices=3, repeat_runs=4, section_length_m=60.0, sensors=SPOT,
                reference="true", trigger_sd_m=0.0, speed_sd_kmh=0.0, dmi_error_sd=0.0)

    def rep(file, sensors=SPOT, **changes):
        cfg = Certification(surfaces=(Surface(crg_file=str(file)),), **{**base, "sensors": sensors, **changes})
        return certify(cfg, progress=False).devices.repeatability_pct.median()

    still = rep(crg, wander_sd_m=0.0, weave_sd_m=0.0)
    assert still == pytest.approx(rep(flat, wander_sd_m=0.0, weave_sd_m=0.0), abs=1e-9)  # the line reads no texture
    assert rep(crg) < still - 10 and rep(flat) > still - 0.5  # a wandering spot reads the sine
    assert rep(crg, sensors=LINE) > rep(crg) + 10  # a 100 mm line averages one period of it
    # The reference line's profile is the section's road: the same as the CSV of it.
    csv = tmp_path / "line.csv"
    pd.DataFrame({"distance_m": np.arange(road.elevation.size) * 0.01,
                  "elevation_m": road.elevation.astype(">f4").astype(float)}).to_csv(csv, index=False, float_format="%.9g")
    by_csv = Certification(surfaces=(Surface(road_file=str(csv)),), wander_sd_m=0.0, weave_sd_m=0.0, **base)
    by_crg = Certification(surfaces=(Surface(crg_file=str(flat)),), wander_sd_m=0.0, weave_sd_m=0.0, **base)
    a, b = (certify(c, progress=False).devices for c in (by_csv, by_crg))
    np.testing.assert_allclose(a.accuracy_pct, b.accuracy_pct, atol=1e-6)
    with pytest.raises(ValueError, match="^surface.texture: is given beside crg_file"):
        Surface(crg_file=str(crg), texture="open_graded")


def test_the_belgian_block_is_a_surface_too_short_for_a_certification_section():
    # The official OpenCRG sample holds 10 m of road: a measured surface, but
    # no 161 m test section; the refusal says so by its key and its length.
    belgian = DATA / "opencrg" / "belgian_block.crg"
    surface = Surface(crg_file=str(belgian))
    assert surface.label == "belgian_block"
    cfg = Certification(surfaces=(surface,), speeds_kmh=(30.0,), devices=2, repeat_runs=2)
    with pytest.raises(ValueError, match=r"^surface.crg_file: .* holds 10 m of road; a run of certification.section_length_m"):
        certify(cfg, progress=False)
