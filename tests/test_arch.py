"""--arch: an arch this machine cannot run is one line and exit 2 before anything is
written or run (ringsim_ti.archprobe), in ``run``, ``study`` and the API.

The unavailable paths run against simulated machines (run_probe replaced), so they
hold on a GPU machine too; the real probe script runs for cpu (every machine has
it) and for metal, which no machine gives float64 kernels on (Linux: no Metal,
Taichi falls back; macOS: Metal has no f64)."""
import pytest

from ringsim_ti import archprobe
from ringsim_ti.cli import main
from ringsim_ti.errors import InputError

from helpers import EA111, ea111_sections, write_case

OK_F64 = archprobe.F64_MARK + "\n"
FELL_BACK = "[W] [misc.py:adaptive_arch_select@758] Arch=[<Arch.cuda: 3>] is not supported, " \
            "falling back to CPU\n"
# what the probe prints on machines: arch -> (returncode, stdout, stderr)
NO_GPU = {
    "cuda": (0, f"{archprobe.ARCH_MARK}x64\n{OK_F64}", FELL_BACK),
    "vulkan": (0, f"{archprobe.ARCH_MARK}x64\n{OK_F64}", FELL_BACK),
    "metal": (0, f"{archprobe.ARCH_MARK}x64\n{OK_F64}", FELL_BACK),
}
VULKAN_ONLY = dict(NO_GPU, vulkan=(0, f"{archprobe.ARCH_MARK}vulkan\n{OK_F64}", ""))


@pytest.fixture
def machine(monkeypatch):
    """Simulate a machine: call with {arch: probe output}; returns the probe call log."""
    calls = []

    def use(outputs):
        def fake_run_probe(arch, timeout=archprobe.PROBE_TIMEOUT_S):
            assert arch != "cpu", "cpu must not be probed"
            calls.append(arch)
            return outputs[arch]

        monkeypatch.setattr(archprobe, "_cache", {})
        monkeypatch.setattr(archprobe, "run_probe", fake_run_probe)
        return calls

    return use


@pytest.mark.parametrize("arch, output, ok, fragment", [
    ("cuda", (0, f"{archprobe.ARCH_MARK}cuda\n{OK_F64}", ""), True, None),
    ("cuda", (0, f"{archprobe.ARCH_MARK}x64\n{OK_F64}", FELL_BACK), False,
     "not available on this machine (Taichi fell back to cpu (x64))"),
    ("vulkan", (0, f"{archprobe.ARCH_MARK}arm64\n", ""), False, "fell back to cpu (arm64)"),
    ("cuda", (-11, "", "[W] libcuda.so lib not found.\n"), False,
     "Taichi crashed starting it (signal 11)"),
    ("vulkan", (1, "", "Traceback (most recent call last):\nRuntimeError: no device\n"), False,
     "Taichi could not start it (RuntimeError: no device)"),
    ("cuda", (None, "", ""), False, "did not start within"),
    ("metal", (1, f"{archprobe.ARCH_MARK}metal\n", "TaichiTypeError: f64 unsupported\n"),
     False, "no float64 kernels on it (TaichiTypeError: f64 unsupported)"),
])
def test_parse_probe(arch, output, ok, fragment):
    result = archprobe.parse_probe(arch, *output)
    assert result.ok is ok
    if fragment is not None:
        assert fragment in result.problem


def test_cpu_is_never_probed(machine):
    calls = machine({})
    assert archprobe.resolve_arch("cpu") == "cpu"
    assert calls == []


def test_gpu_means_cuda_else_vulkan_and_probes_are_cached(machine):
    calls = machine(VULKAN_ONLY)
    assert archprobe.resolve_arch("gpu") == "vulkan"
    assert archprobe.resolve_arch("vulkan") == "vulkan"
    assert calls == ["cuda", "vulkan"]       # each arch probed once per process
    with pytest.raises(InputError) as err:
        archprobe.resolve_arch("cuda")
    assert err.value.message() == ("--arch: arch = 'cuda': not available on this machine "
                                   "(Taichi fell back to cpu (x64)) (allowed cpu, vulkan, gpu)")
    assert calls == ["cuda", "vulkan"]


def test_no_gpu_lists_what_each_arch_did(machine):
    machine(NO_GPU)
    with pytest.raises(InputError) as err:
        archprobe.resolve_arch("gpu")
    msg = err.value.message()
    assert msg.startswith("--arch: arch = 'gpu': no usable GPU: cuda: not available")
    assert "vulkan: not available" in msg and msg.endswith("(allowed cpu)")


def test_real_probe_script_on_the_cpu():
    code, out, err = archprobe.run_probe("cpu")
    assert code == 0, err
    result = archprobe.parse_probe("cpu", code, out, err)
    assert result.actual in archprobe.CPU_ARCH_NAMES     # the script reports Taichi's choice
    assert archprobe.F64_MARK in out                     # and ran its float64 kernel


def _assert_arch_error(capsys, argv, arch, out_file):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2, (out, err)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"ringsim: error: --arch: arch = '{arch}': "), lines[0]
    assert "(allowed cpu" in lines[0]
    assert list(out_file.parent.iterdir()) == [], "nothing may be written"


@pytest.mark.parametrize("arch", ["cuda", "vulkan", "metal", "gpu"])
def test_run_with_unavailable_arch(arch, machine, monkeypatch, capsys, tmp_path):
    machine(NO_GPU)

    def no_simulation(*a, **k):
        raise AssertionError("simulated although the arch is unavailable")

    monkeypatch.setattr("ringsim_ti.model.run_model", no_simulation)
    case = write_case(tmp_path)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    _assert_arch_error(capsys, ["run", str(case), "-o", str(out_dir / "r.h5"), "--arch", arch],
                       arch, out_dir / "r.h5")


def test_study_with_unavailable_arch(machine, capsys, tmp_path):
    machine(NO_GPU)
    out = tmp_path / "s.h5"
    _assert_arch_error(capsys, ["study", str(EA111.parent / "tolerance_study.toml"), "-o",
                                str(out), "--arch", "cuda", "--samples", "4"], "cuda", out)


def test_run_model_raises_the_same_input_error(machine, tmp_path):
    from ringsim_ti.case import resolve_cases
    from ringsim_ti.model import run_model

    machine(NO_GPU)
    with pytest.raises(InputError, match="--arch: arch = 'vulkan': not available"):
        run_model(resolve_cases(write_case(tmp_path)), arch="vulkan")


def test_metal_real_probe(capsys, tmp_path, monkeypatch):
    """No machine runs the float64 kernels on Metal: the real probe refuses it."""
    monkeypatch.setattr(archprobe, "_cache", {})
    sections, ops = ea111_sections()
    case = write_case(tmp_path, sections, ops[-1:])
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    _assert_arch_error(capsys, ["run", str(case), "-o", str(out_dir / "r.h5"), "--arch",
                                "metal"], "metal", out_dir / "r.h5")


def test_fallback_after_a_passing_probe_is_caught_at_start(tmp_path):
    """The device may go between probe and start: init_taichi checks the arch Taichi
    started on. In a child process (this one's Taichi runtime is the session's)."""
    import os
    import subprocess
    import sys

    from helpers import ROOT

    code = ("from ringsim_ti import archprobe, runtime\n"
            "from ringsim_ti.errors import InputError\n"
            "archprobe._cache['cuda'] = archprobe.ProbeResult('cuda', 'cuda')  # probe: yes\n"
            "import taichi as ti\n"
            "real_init = ti.init\n"
            "ti.init = lambda **kw: real_init(**dict(kw, arch=ti.cpu))  # starts on the cpu\n"
            "try:\n"
            "    runtime.init_taichi('cuda')\n"
            "except InputError as exc:\n"
            "    print('ERR', exc.message())\n"
            "started = runtime.init_taichi('cpu')\n"
            "print('STATE', started, runtime.current_arch())\n")
    env = dict(os.environ, RINGSIM_TI_CACHE=str(tmp_path),
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert "ERR --arch: arch = 'cuda': Taichi started on x64 instead" in r.stdout or \
        "ERR --arch: arch = 'cuda': Taichi started on arm64 instead" in r.stdout, r.stdout
    assert "STATE cpu cpu" in r.stdout          # the process can still start on the cpu
