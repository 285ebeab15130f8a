import subprocess
import sys

import pytest

from vision_motion import cli


def test_help_lists_and_exits_zero(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--help"])
    assert exc.value.code == 0
    assert "vision-motion" in capsys.readouterr().out


def test_no_command_is_usage_error(capsys):
    assert cli.main([]) == 2
    assert "usage" in capsys.readouterr().err


def test_unknown_command_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["no-such-command"])
    assert exc.value.code == 2


def test_python_dash_m_entry_point():
    out = subprocess.run([sys.executable, "-m", "vision_motion", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.startswith("vision-motion ")


def test_help_does_not_import_heavy_modules():
    code = (
        "import sys; from vision_motion import cli; cli.build_parser(); "
        "heavy = [m for m in ('cv2', 'cvxpy', 'sklearn', 'matplotlib', 'scipy') if m in sys.modules]; print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
