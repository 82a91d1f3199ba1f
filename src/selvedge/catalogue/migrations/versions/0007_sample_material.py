"""The sample's shading parameters beyond Lambert: specular, anisotropy and sheen, fitted at ingest.

A nullable JSON column ``material`` on samples (:meth:`selvedge.capture.material.ShadingFit.to_dict`).
Samples stored before keep null: their API response says ``material: null`` and their exports are as
before.

Revision ID: 0007
Revises: 0006
Create Date: 2026-12-17
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0007"
down_revision = "0006"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("samples") as batch:
        batch.add_column(sa.Column("material", sa.JSON(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("samples") as batch:
        batch.drop_column("material")
