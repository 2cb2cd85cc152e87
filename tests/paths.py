"""Where the tests' data files live: inside the repository (``tests/data``), never beside it."""
from pathlib import Path

#: The folder of the test data (see its README.md).
DATA = Path(__file__).resolve().parent / "data"
#: ToolboxLS 1.1 operator outputs on a small Air3D grid (tests/data/README.md).
TOOLBOXLS_AIR3D_FIXTURES = DATA / "toolboxls-air3d-kernel-fixtures.mat"
