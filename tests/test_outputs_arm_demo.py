"""The arm demo names its muscles once (demos.ARM_MUSCLES), and its CSV and
figure carry units: rad for the joint angles, N and F/Fo for the forces, m for
the moment arms."""

from symmuscle import demos
from symmuscle.model.description import build_model


def test_the_arm_demo_names_its_muscles_once():
    model = build_model("arm")
    assert sorted(demos.ARM_MUSCLES) == sorted(m.name for m in model.axial_springs())
    assert demos.ARM_MUSCLES == demos.ARM_FLEXORS + demos.ARM_EXTENSORS
    rest = {k: float(v) for k, v in demos.arm_excitation(0.0).items()}
    assert list(rest) == list(demos.ARM_MUSCLES)
    pulse = {k: float(v) for k, v in demos.arm_excitation(0.4).items()}
    assert all(pulse[m] > 0.29 for m in demos.ARM_FLEXORS)
    assert all(abs(pulse[m] - 0.2) < 1e-6 for m in demos.ARM_EXTENSORS)
    assert len(demos.build_arm().controllers()) == len(demos.ARM_MUSCLES)


def test_the_arm_demo_csv_and_figure_carry_units(tmp_path):
    outcome = demos.run_arm(out_dir=tmp_path, t_final=0.02)
    header = outcome["files"][0].read_text().splitlines()[0].split(",")
    assert header[:3] == ["t (s)", "r_shoulder_elev.value (rad)", "r_elbow_flex.value (rad)"]
    for m in demos.ARM_MUSCLES:
        assert f"{m}.normalized_force (F/Fo)" in header and f"{m}.force (N)" in header
        assert f"{m}.moment_arm.r_elbow_flex (m)" in header
    result = outcome["result"]
    fig = result.plot(None, [["r_elbow_flex.value"],
                             [f"{m}.normalized_force" for m in demos.ARM_MUSCLES]])
    assert [ax.get_ylabel() for ax in fig.axes] == ["value (rad)", "normalized force (F/Fo)"]
