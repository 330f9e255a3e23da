"""Shared fixtures: the real judo-rai assets (fetched once), small real environments."""

import pytest

from paint_data.assets import ensure_assets


@pytest.fixture(scope="session")
def assets():
    return ensure_assets()
