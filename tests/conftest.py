"""Shared pytest setup for rsra-hil tests.

Tests run inside the workspace environment (``scripts/test`` sources
``scripts/env.sh``); ``tests/`` is put on sys.path so tests can
``import rosproc`` (process helpers: isolated ROS_DOMAIN_ID, guaranteed kill).
"""
import os
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent
sys.path.insert(0, str(TESTS))


def pytest_sessionstart(session):
    if 'AMENT_PREFIX_PATH' not in os.environ or not os.environ.get('VIRTUAL_ENV'):
        pytest.exit('run the tests with scripts/test (or from a shell that sourced '
                    'scripts/env.sh after scripts/setup.sh)', returncode=4)


@pytest.fixture
def ros_env():
    """Environment for a child ROS process group: fresh domain id, localhost discovery."""
    import rosproc
    return rosproc.ros_env()
