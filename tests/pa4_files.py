"""Where the tests find the CS5625 PA4 framework's files and example images: ../shared/pa4
beside the checkout (this project's machines), or the folder SSAO_INSPECTOR_PA4 names (it
holds framework/ and examples/, as ../shared/pa4 does). The files are the course's: the
project does not copy them in, so a user's clone has none and these tests skip, saying why.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

VARIABLE = "SSAO_INSPECTOR_PA4"


def _pa4() -> Path | None:
    given = os.environ.get(VARIABLE)
    for folder in ([Path(given)] if given else []) + \
            [Path(__file__).resolve().parents[2] / "shared" / "pa4"]:
        if (folder / "framework" / "models" / "default-scene.obj").is_file():
            return folder
    return None


PA4 = _pa4()
FRAMEWORK = None if PA4 is None else PA4 / "framework"
EXAMPLES = None if PA4 is None else PA4 / "examples"
needs_pa4 = pytest.mark.skipif(
    PA4 is None, reason="the CS5625 PA4 framework's files are not here (../shared/pa4 beside "
    f"the checkout, or {VARIABLE}=FOLDER holding framework/ and examples/): the course's "
    "files are not part of the project")
