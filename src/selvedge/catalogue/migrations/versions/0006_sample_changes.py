"""A change log: which samples each write changed, so the search index updates instead of rebuilding.

Every write records its generation and the ids of the samples it touched (a deleted one included);
an index at an older generation reads just those samples again.  Existing catalogues start with an
empty log: an index is built from the rows when a process starts, so nothing older is needed.

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-17
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0006"
down_revision = "0005"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "sample_changes",
        sa.Column("generation", sa.Integer(), nullable=False),
        sa.Column("sample_id", sa.String(length=36), nullable=False),
        sa.PrimaryKeyConstraint("generation", "sample_id"),
    )


def downgrade() -> None:
    op.drop_table("sample_changes")
