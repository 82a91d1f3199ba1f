"""Initial catalogue: samples, fibres, tags, files, tokens, full-text index.

Revision ID: 0001
Revises:
Create Date: 2026-12-12
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

from selvedge.catalogue import fts

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "samples",
        sa.Column("id", sa.String(36), primary_key=True),
        sa.Column("name", sa.String(200), nullable=False),
        sa.Column("article_number", sa.String(100)),
        sa.Column("description", sa.Text()),
        sa.Column("construction", sa.String(40)),
        sa.Column("structure", sa.String(60)),
        sa.Column("weight_gsm", sa.Float()),
        sa.Column("width_cm", sa.Float()),
        sa.Column("supplier", sa.String(200)),
        sa.Column("colour_names", sa.JSON(), nullable=False),
        sa.Column("extra", sa.JSON(), nullable=False),
        sa.Column("pixel_size_mm", sa.Float()),
        sa.Column("width_mm", sa.Float()),
        sa.Column("height_mm", sa.Float()),
        sa.Column("width_px", sa.Integer(), nullable=False),
        sa.Column("height_px", sa.Integer(), nullable=False),
        sa.Column("repeat_x_mm", sa.Float()),
        sa.Column("repeat_y_mm", sa.Float()),
        sa.Column("colour_l", sa.Float()),
        sa.Column("colour_a", sa.Float()),
        sa.Column("colour_b", sa.Float()),
        sa.Column("colour_family", sa.String(20)),
        sa.Column("dominant_colours", sa.JSON(), nullable=False),
        sa.Column("surface_descriptor", sa.LargeBinary()),
        sa.Column("descriptor_version", sa.Integer(), nullable=False),
        sa.Column("source", sa.String(20), nullable=False),
        sa.Column("source_digest", sa.String(64), nullable=False, unique=True),
        sa.Column("capture", sa.JSON(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
    )
    for column in ("name", "article_number", "construction", "structure", "weight_gsm", "supplier",
                   "colour_family", "created_at"):
        op.create_index(f"ix_samples_{column}", "samples", [column])
    op.create_table(
        "sample_fibres",
        sa.Column("sample_id", sa.String(36), sa.ForeignKey("samples.id", ondelete="CASCADE"), primary_key=True),
        sa.Column("position", sa.Integer(), primary_key=True),
        sa.Column("fibre", sa.String(40), nullable=False),
        sa.Column("percent", sa.Float(), nullable=False),
    )
    op.create_index("ix_sample_fibres_fibre", "sample_fibres", ["fibre"])
    op.create_table(
        "sample_tags",
        sa.Column("sample_id", sa.String(36), sa.ForeignKey("samples.id", ondelete="CASCADE"), primary_key=True),
        sa.Column("tag", sa.String(60), primary_key=True),
    )
    op.create_index("ix_sample_tags_tag", "sample_tags", ["tag"])
    op.create_table(
        "sample_files",
        sa.Column("id", sa.Integer(), primary_key=True, autoincrement=True),
        sa.Column("sample_id", sa.String(36), sa.ForeignKey("samples.id", ondelete="CASCADE"), nullable=False),
        sa.Column("role", sa.String(60), nullable=False),
        sa.Column("digest", sa.String(64), nullable=False),
        sa.Column("media_type", sa.String(60), nullable=False),
        sa.Column("extension", sa.String(10), nullable=False),
        sa.Column("size_bytes", sa.Integer(), nullable=False),
        sa.Column("width", sa.Integer()),
        sa.Column("height", sa.Integer()),
        sa.UniqueConstraint("sample_id", "role"),
    )
    op.create_index("ix_sample_files_digest", "sample_files", ["digest"])
    op.create_table(
        "api_tokens",
        sa.Column("id", sa.Integer(), primary_key=True, autoincrement=True),
        sa.Column("name", sa.String(100), nullable=False),
        sa.Column("digest", sa.String(64), nullable=False, unique=True),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("last_used_at", sa.DateTime(timezone=True)),
    )
    fts.install(op.get_bind())


def downgrade() -> None:
    fts.uninstall(op.get_bind())
    for table in ("api_tokens", "sample_files", "sample_tags", "sample_fibres", "samples"):
        op.drop_table(table)
