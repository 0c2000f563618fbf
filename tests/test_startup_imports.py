"""What a command's start imports: an engine command (check, run, ...) builds a parser of the
engine's commands only, so the plug-ins' modules (the paper's analyses, the FMU tools) stay
unimported; the stability report imports scipy only to compute a verdict. The full parser is
built for help, a plug-in command and a misspelled one."""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from crawlerfeed.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]


def test_an_engine_command_imports_no_plugin_command():
    code = ("import sys\nfrom crawlerfeed.cli import main\nimport crawlerfeed.coupling.report\n"
            "scipy = 'scipy' in sys.modules\n"
            f"main(['check', {str(ROOT / 'scenarios' / 'single_drive.yaml')!r}])\n"
            "print(sorted(m for m in sys.modules if m.endswith(('cli_analysis', 'friction_study', 'cli_fmu', "
            "'cli_ssp', 'cli_sweep', 'identify', 'uncertainty', 'predict', 'linear.cli'))), scipy)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          cwd=tempfile.gettempdir())   # outside the checkout, whose crawlerfeed/ would shadow the install
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "[] False"


def test_help_and_a_misspelled_command_name_the_plugin_commands(capsys):
    assert {"sweep", "critical-speed", "export-fmu"} <= set(build_parser()._subparsers._group_actions[0].choices)
    assert set(build_parser("run")._subparsers._group_actions[0].choices) >= {"run", "check"}
    with pytest.raises(SystemExit):
        main(["chek", "x.yaml"])
    assert "critical-speed" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    assert "--vary" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["-h", "run"])  # the top-level help, every command in it
    assert "critical-speed" in capsys.readouterr().out
