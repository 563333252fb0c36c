"""Shared helpers for the protocol-core tests."""

from __future__ import annotations

import numpy as np
import pytest

from refagent.protocol import GroundingStore, ProtocolParams


@pytest.fixture
def params() -> ProtocolParams:
    return ProtocolParams.default()


@pytest.fixture
def store(params: ProtocolParams) -> GroundingStore:
    return GroundingStore(params)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)
