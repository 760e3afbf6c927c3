"""The native FMUs' binaries for other platforms (``cosim build --native`` with the ``[cross]``
extra, cosim/fmu/cross_build.py; docs/third-party.md, "Platforms and FMI versions"), checked by
reading them: each exports the FMI functions the host compiler's binary exports and nothing else,
imports only the platform's C runtime and math library, the Linux ones no glibc symbol newer than
2.17; the cross-built Linux x86-64 binaries give our master the paper scenario's CSV to the byte
as gcc's do, and the plain C host the same outputs; the ARM64 ones, under qemu-user, the plain C
host's outputs to the last digit, and so do the Windows ones under wine; and without
the toolchain the build says in one line what it left out. The paper scenario's own inputs and the
closed loop on every platform: tests/native/test_native_cross_loop.py.
"""
import re
import shutil
import struct
import subprocess
import zipfile
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner
from fmpy import read_model_description

from cosim.fmu import cross_build
from cosim.fmu.native_build import build_native, fmi_headers
from cosim.cli import main
from cosim.master.run import run_scenario
from scenario_util import PROJECT, write_scenario

needs_zig = pytest.mark.skipif(cross_build.zig() is None, reason="needs the cross toolchain: pip install '.[cross]'")
MODEL = "TractionMotor"


def _read(*command) -> str:
    result = subprocess.run([str(c) for c in command], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_without_the_toolchain_the_build_says_in_one_line_what_it_left_out(native_fmus, tmp_path, monkeypatch):
    monkeypatch.setattr(cross_build, "zig", lambda: None)
    result = CliRunner().invoke(main, ["build", "--native", MODEL, "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert result.stderr.strip() == cross_build.NOTE and "\n" not in cross_build.NOTE
    with zipfile.ZipFile(tmp_path / "native" / f"{MODEL}.fmu") as archive:
        assert [n for n in archive.namelist() if n.startswith("binaries/")] == [f"binaries/linux64/{MODEL}.so"]


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def unpacked(request, native_fmus, tmp_path_factory):
    """One model built with every platform's binary, unpacked: (folder, FMI version, the FMI
    functions the host compiler's binary of it exports)."""
    if cross_build.zig() is None:
        pytest.skip("needs the cross toolchain: pip install '.[cross]'")
    out = tmp_path_factory.mktemp(f"cross-fmi{request.param}")
    fmu, _ = build_native(MODEL, out, fmi_version=request.param, cross=True)
    gcc, _ = build_native(MODEL, out / "gcc", fmi_version=request.param)
    folder = out / "unpacked"
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    with zipfile.ZipFile(gcc) as archive:
        host = archive.extract(f"binaries/{HOST_FOLDER[request.param]}/{MODEL}.so", out / "gcc")
    exports = {line.split()[-1] for line in _read("nm", "-D", "--defined-only", host).splitlines() if line.strip()}
    return folder, request.param, exports


HOST_FOLDER = {2: "linux64", 3: "x86_64-linux"}


def _binary(folder, version, kind) -> Path:
    (path,) = [p for p in cross_build.cross_binaries(MODEL, version) if f"/{kind}" in p or p.endswith(kind)]
    return folder / path


@needs_zig
def test_every_platform_has_its_binary(unpacked):
    folder, version, exports = unpacked
    for path in cross_build.cross_binaries(MODEL, version):
        assert (folder / path).stat().st_size > 10_000, path


@needs_zig
def test_the_windows_dll_exports_the_fmi_functions_and_imports_only_the_universal_c_runtime(unpacked):
    folder, version, promised = unpacked
    listing = _read("objdump", "-p", _binary(folder, version, ".dll"))
    assert "file format pei-x86-64" in _read("objdump", "-f", _binary(folder, version, ".dll"))
    table = listing.split("[Ordinal/Name Pointer] Table")[1].split("\n\n")[0]
    exports = set(re.findall(r"\]\s+(\w+)$", table, re.MULTILINE))
    assert exports == promised
    imports = set(re.findall(r"DLL Name: (\S+)", listing))
    assert imports and all(re.fullmatch(r"api-ms-win-crt-\w+-l1-1-0\.dll|KERNEL32\.dll", i) for i in imports), imports


@needs_zig
@pytest.mark.parametrize("machine", [183, 62], ids=["aarch64", "x86_64"])  # ELF's EM_AARCH64, EM_X86_64
def test_the_linux_libraries_need_libc_and_libm_of_glibc_2_17_at_most(unpacked, machine):
    folder, version, exports = unpacked
    library = _binary(folder, version, "aarch64-linux" if machine == 183 else HOST_FOLDER[version])
    header = library.read_bytes()[:20]
    assert header[:5] == b"\x7fELF\x02" and struct.unpack("<H", header[18:20])[0] == machine  # ELF64
    assert set(re.findall(r"NEEDED\s+(\S+)", _read("objdump", "-p", library))) <= {"libc.so.6", "libm.so.6"}
    symbols = _read("objdump", "-T", library)
    versions = {tuple(map(int, v.split("."))) for v in re.findall(r"GLIBC_([0-9.]+)", symbols)}
    assert versions and max(versions) <= (2, 17), versions
    defined = {line.split()[-1] for line in symbols.splitlines() if re.match(r"[0-9a-f]{16} ", line)
               and "*UND*" not in line}
    assert defined == exports


def _macho_slices(data: bytes) -> list[str]:
    """The architectures of a Mach-O file, thin or universal (<mach-o/fat.h>, <mach-o/loader.h>)."""
    names = {0x01000007: "x86_64", 0x0100000C: "arm64"}
    if struct.unpack(">I", data[:4])[0] == 0xCAFEBABE:
        count = struct.unpack(">I", data[4:8])[0]
        return [names[struct.unpack(">i", data[8 + 20 * k:12 + 20 * k])[0]] for k in range(count)]
    assert data[:4] == b"\xcf\xfa\xed\xfe"
    return [names[struct.unpack("<i", data[4:8])[0]]]


@needs_zig
def test_the_macos_libraries_export_the_fmi_functions_and_link_only_libsystem(unpacked):
    if shutil.which("llvm-objdump") is None:
        pytest.skip("needs llvm-objdump (Debian: apt install llvm) to read Mach-O files")
    folder, version, promised = unpacked
    dylibs = [folder / p for p in cross_build.cross_binaries(MODEL, version) if p.endswith(".dylib")]
    architectures = sorted(a for d in dylibs for a in _macho_slices(d.read_bytes()))
    assert architectures == ["arm64", "x86_64"]  # FMI 2.0: one universal file; FMI 3.0: one file each
    for dylib in dylibs:
        for arch in _macho_slices(dylib.read_bytes()):
            used = _read("llvm-objdump", "--macho", "--dylibs-used", f"--arch={arch}", dylib).splitlines()[1:]
            assert [u.split()[0] for u in used] == [f"@rpath/{MODEL}.dylib", "/usr/lib/libSystem.B.dylib"]
            headers = _read("llvm-objdump", "--macho", "--private-headers", f"--arch={arch}", dylib)
            minos = {"x86_64": "10.15", "arm64": "11.0"}[arch]  # not this toolchain's own macOS
            assert re.search(rf"minos {re.escape(minos)}$", headers, re.MULTILINE), arch
            assert arch != "arm64" or "LC_CODE_SIGNATURE" in headers  # arm64 macOS runs only signed code
            trie = _read("llvm-objdump", "--macho", "--exports-trie", f"--arch={arch}", dylib)
            exports = {name[1:] for name in re.findall(r"^0x[0-9A-F]+\s+(_\w+)", trie, re.MULTILINE)}
            # and the two symbols Apple's linker adds to every dylib for dyld (its header, the DSO handle)
            assert exports == promised | {"_mh_dylib_header", "__dso_handle"}


def test_a_universal_binary_holds_each_slice_page_aligned():
    thin = [b"\xcf\xfa\xed\xfe" + struct.pack("<ii", cpu, 3) + bytes(100 + k) for k, cpu in
            enumerate((0x01000007, 0x0100000C))]
    fat = cross_build.universal(thin)
    assert _macho_slices(fat) == ["x86_64", "arm64"]
    for k, data in enumerate(thin):
        _, _, offset, size, align = struct.unpack(">iiIII", fat[8 + 20 * k:28 + 20 * k])
        assert offset % (1 << align) == 0 and fat[offset:offset + size] == data


# ---- the binaries run: Linux x86-64 in our master, ARM64 under qemu-user ------------------

PAPER_FMUS = ("ReadhesionController", "TractionMotor", "RollerRig")


def test_the_glibc_2_17_binaries_give_our_master_the_gcc_builds_csv_to_the_byte(native_fmus, cross_fmus,
                                                                                  tmp_path):
    csv = {}
    for kind, fmus in (("gcc", native_fmus), ("cross", cross_fmus)):
        doc = yaml.safe_load((PROJECT / "scenarios" / "paper-with-controller.yaml").read_text())
        for spec in doc["fmus"].values():
            spec["path"] = str(fmus[spec.pop("build")])
        csv[kind] = tmp_path / f"{kind}.csv"
        doc["output"]["csv"] = str(csv[kind])
        assert run_scenario(write_scenario(tmp_path, doc, f"{kind}.yaml")).status.completed
    assert csv["cross"].read_bytes() == csv["gcc"].read_bytes()
    assert len(csv["gcc"].read_bytes()) > 1_000_000  # 3.5 s at 1e-4 s, every variable named


# ---- the plain C host on the glibc 2.17 binary, and on the ARM64 Linux one under qemu-user -------

ARM64_ROOT = Path("/usr/aarch64-linux-gnu")  # Debian's libc6-arm64-cross


HOST_FLAGS = ["-std=c11", "-Wall", "-Werror", f"-I{fmi_headers()}", str(PROJECT / "tests" / "c_host" / "host.c")]


@pytest.fixture(scope="module")
def gcc_host(tmp_path_factory) -> Path:
    """tests/c_host/host.c built for this machine."""
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    host = tmp_path_factory.mktemp("gcc-host") / "host"
    _read("gcc", *HOST_FLAGS, "-ldl", "-o", host)
    return host


def _host_args(native_fmus, cross_fmus, name, tmp_path) -> list[str]:
    """Both builds of FMU ``name`` unpacked into tmp_path/gcc and tmp_path/cross, and host.c's
    arguments after the library: 2,000 steps with test_native's constant inputs."""
    from test_native import DRIVE, H, OUTPUT

    for kind, fmu in (("gcc", native_fmus[name]), ("cross", cross_fmus[name])):
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(tmp_path / kind)
    md = read_model_description(cross_fmus[name])
    assert md.guid == read_model_description(native_fmus[name]).guid  # the same sources
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return [(tmp_path / "cross" / "resources").as_uri(), md.guid, "2000", repr(H), str(vr[OUTPUT[name]]),
            *(f"{vr[n]}={v!r}" for n, v in DRIVE[name].items())]


@pytest.mark.parametrize("name", PAPER_FMUS)
def test_the_glibc_2_17_binaries_print_in_the_plain_c_host_what_gccs_binaries_print(native_fmus, cross_fmus,
                                                                                    gcc_host, name, tmp_path):
    args = _host_args(native_fmus, cross_fmus, name, tmp_path)
    here = _read(gcc_host, tmp_path / "gcc" / "binaries" / "linux64" / f"{name}.so", *args)
    there = _read(gcc_host, tmp_path / "cross" / "binaries" / "linux64" / f"{name}.so", *args)
    assert there == here and len(set(here.split())) > 1  # 2,000 values printed with 17 digits, not flat


@pytest.fixture(scope="module")
def hosts(cross_fmus, gcc_host, tmp_path_factory):
    """tests/c_host/host.c built for this machine (gcc) and for ARM64 Linux (the cross toolchain)."""
    if shutil.which("qemu-aarch64") is None or not ARM64_ROOT.is_dir():
        pytest.skip("needs qemu-user and libc6-arm64-cross (README: cross builds)")
    host = tmp_path_factory.mktemp("arm64-host") / "host-arm64"
    _read(*cross_build.zig(), "cc", "-target", cross_build.LINUX_ARM, *HOST_FLAGS, "-ldl", "-o", host)
    return gcc_host, ["qemu-aarch64", "-L", str(ARM64_ROOT), str(host)]


@pytest.mark.parametrize("name", PAPER_FMUS)
def test_the_arm64_binary_under_qemu_prints_what_gccs_binary_prints_to_the_last_digit(native_fmus, cross_fmus,
                                                                                      hosts, name, tmp_path):
    args = _host_args(native_fmus, cross_fmus, name, tmp_path)
    host, arm64 = hosts
    here = _read(host, tmp_path / "gcc" / "binaries" / "linux64" / f"{name}.so", *args)
    there = _read(*arm64, tmp_path / "cross" / "binaries" / "aarch64-linux" / f"{name}.so", *args)
    assert there == here and len(set(here.split())) > 1  # 2,000 values printed with 17 digits, not flat


# ---- the Windows binary runs: the plain C host built for Windows, under wine -------------------

def wine(folder: Path) -> tuple[str, dict]:
    """wine64 (Debian installs it outside PATH) and its environment: quiet, its prefix in ``folder``;
    skips the test without it."""
    command = shutil.which("wine64") or shutil.which("wine64", path="/usr/lib/wine")
    if command is None:
        pytest.skip("needs wine (Debian: apt install wine64) to run the Windows binaries")
    return command, {"WINEDEBUG": "-all", "WINEPREFIX": str(folder / "prefix"), "PATH": "/usr/bin:/bin",
                     "HOME": str(folder)}


@pytest.fixture(scope="module")
def windows_host(cross_fmus, tmp_path_factory):
    folder = tmp_path_factory.mktemp("windows-host")
    command, env = wine(folder)
    _read(*cross_build.zig(), "cc", "-target", cross_build.WINDOWS, *HOST_FLAGS, "-o", folder / "host.exe")
    return [command, str(folder / "host.exe")], env


@pytest.mark.parametrize("name", PAPER_FMUS)
def test_the_windows_binary_under_wine_prints_what_gccs_binary_prints(native_fmus, cross_fmus, windows_host,
                                                                       gcc_host, name, tmp_path):
    args = _host_args(native_fmus, cross_fmus, name, tmp_path)
    here = _read(gcc_host, tmp_path / "gcc" / "binaries" / "linux64" / f"{name}.so", *args).split()
    command, env = windows_host
    dll = "Z:" + str(tmp_path / "cross" / "binaries" / "win64" / f"{name}.dll").replace("/", "\\")
    result = subprocess.run([*command, dll, *args], capture_output=True, text=True, env=env, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    there = result.stdout.split()
    assert len(there) == len(here) == 2000 and len(set(here)) > 1
    assert there == here  # to the last of 17 digits: the FMUs compute cos, sin, exp themselves
