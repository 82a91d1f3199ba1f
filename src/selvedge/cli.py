"""The ``selvedge`` command: thin Typer commands over the library.

User errors (bad files, bad options) end with one line on stderr and exit
status 2; nothing is left half-written, because every command writes
through :mod:`selvedge.files`.

SIGINT, SIGTERM and SIGHUP end a command with one line on stderr saying what
was interrupted, and exit status 130, 143 or 129 (128 + the signal's number):
:func:`main` turns each into an :class:`Interrupted` exception, so every
``with`` block unwinds and removes its temporaries.  A signal the caller
chose to ignore (``nohup``) stays ignored.
"""

from __future__ import annotations

import json
import signal
import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Optional

import numpy as np
import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TaskID, TaskProgressColumn, TextColumn, TimeElapsedColumn
from rich.table import Table

from selvedge.catalogue.blobs import BLOB_URL_ENV, blob_url_help
from selvedge.errors import InputError

app = typer.Typer(
    name="selvedge",
    help="Selvedge: capture textile swatches with photometric stereo, catalogue and view them.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)
lights_app = typer.Typer(help="Check and plan light layouts.", no_args_is_help=True, rich_markup_mode=None)
app.add_typer(lights_app, name="lights")
token_app = typer.Typer(help="Bearer tokens for the API's writes.", no_args_is_help=True, rich_markup_mode=None)
app.add_typer(token_app, name="token")

CatalogueOption = Annotated[
    Path, typer.Option("--catalogue", envvar="SELVEDGE_CATALOGUE", help="Catalogue folder.")
]
DatabaseOption = Annotated[
    Optional[str],
    typer.Option("--database-url", envvar="SELVEDGE_DATABASE_URL", help="Database URL (default SQLite in the catalogue)."),
]
BlobOption = Annotated[
    Optional[str], typer.Option("--blob-url", envvar=BLOB_URL_ENV, help=blob_url_help()),
]

# Long paths must not be wrapped into several lines: soft_wrap keeps one line per message.
console = Console(stderr=True, soft_wrap=True)
out = Console(soft_wrap=True, highlight=False)

STAGES = {
    "decode": "Decoding images", "solve": "Solving normals",
    "integrate": "Integrating height", "write": "Writing maps", "render": "Rendering images",
}


class _RichProgress:
    """Adapter from the library's progress callback to a Rich progress bar."""

    def __init__(self, progress: Progress) -> None:
        self.progress = progress
        self.tasks: dict[str, TaskID] = {}

    def __call__(self, stage: str, done: int, total: int) -> None:
        if stage not in self.tasks:
            self.tasks[stage] = self.progress.add_task(STAGES.get(stage, stage), total=total)
        self.progress.update(self.tasks[stage], completed=done, total=total)


class _SynthProgress(_RichProgress):
    """Rendering and writing photographs: 'write' here is images, not maps."""

    def __call__(self, stage: str, done: int, total: int) -> None:
        super().__call__("Writing images" if stage == "write" else stage, done, total)


def _progress_bar() -> Progress:
    return Progress(
        TextColumn("{task.description:<20}"),
        BarColumn(),
        TaskProgressColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=False,
        disable=not console.is_terminal,
    )


@contextmanager
def _progress_part() -> Iterator[_RichProgress]:
    """A progress bar for one part of a job, as the library's progress callback."""
    with _progress_bar() as bar:
        yield _RichProgress(bar)


def fail(message: str) -> None:
    """End the command with a user error: one line on stderr, exit status 2."""
    sys.stderr.write(f"error: {message}\n")
    raise SystemExit(2)


#: The signals that end a command cleanly, and the exit status of each (128 + its number).
SIGNALS = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGHUP: 129}


class Interrupted(BaseException):
    """A signal ended the command (raised by the handlers :func:`main` installs).

    A BaseException, like KeyboardInterrupt, so ``except Exception`` blocks let
    it through while ``finally`` and ``with`` blocks clean up.
    """

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(signal.Signals(self.signum).name)

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name

    @property
    def status(self) -> int:
        return 128 + self.signum  # 130 SIGINT, 143 SIGTERM, 129 SIGHUP


class _Activity:
    """What the running command is doing, for the line an interruption prints."""

    doing: str = ""
    outcome: Optional[Callable[[], str]] = None

    @classmethod
    def set(cls, doing: str, outcome: Optional[Callable[[], str]] = None) -> None:
        cls.doing, cls.outcome = doing, outcome

    @classmethod
    def describe(cls) -> str:
        text = f" while {cls.doing}" if cls.doing else ""
        if cls.outcome is not None:
            try:
                text += f"; {cls.outcome()}"
            except Exception:  # never let the report of an interruption fail
                pass
        return text


def _raise_interrupted(signum: int, frame) -> None:
    from selvedge.files import interrupt

    # The first signal decides; later ones would only interrupt the clean-up it starts.
    for other in SIGNALS:
        signal.signal(other, signal.SIG_IGN)
    interrupt(Interrupted(signum))  # at once, or when a step that must not be split ends


@contextmanager
def _signals_raise() -> Iterator[None]:
    """Turn SIGINT, SIGTERM and SIGHUP into :class:`Interrupted`; restore the previous handlers after."""
    previous = {}
    for signum in SIGNALS:
        try:
            current = signal.getsignal(signum)
            if current is signal.SIG_IGN:  # e.g. nohup: the caller wants this signal ignored
                continue
            previous[signum] = signal.signal(signum, _raise_interrupted)
        except (ValueError, OSError):  # not the main thread, or not settable here
            continue
    try:
        yield
    finally:
        for signum, handler in previous.items():
            try:
                signal.signal(signum, handler if handler is not None else signal.SIG_DFL)
            except (ValueError, OSError):
                pass


@app.command()
def capture(
    folder: Annotated[Path, typer.Argument(help="Capture folder (capture.toml, DiLiGenT or .lp layout).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Output folder for the maps.")],
    method: Annotated[
        Optional[str], typer.Option(help="Solver: ls or robust (default robust for 4+ images, ls for 3).")
    ] = None,
    integration: Annotated[
        Optional[str], typer.Option(help="Height integration: fc, dct or masked (default masked with a mask, else dct).")
    ] = None,
    max_pixels: Annotated[int, typer.Option(help="Refuse images with more pixels than this.")] = 100_000_000,
    color_space: Annotated[
        Optional[str],
        typer.Option(help="How pixel values encode light: auto (the files' own tags), linear or srgb; "
                     "over the capture's color_space."),
    ] = None,
    flatten: Annotated[
        Optional[int],
        typer.Option(help="Remove the best-fit surface of this degree (2: a bowl) from the height, for swatches "
                     "that lay flat; 0 turns off the capture's own flatten. A correction, not a calibration."),
    ] = None,
    allow_dark: Annotated[
        bool, typer.Option(help="Use images that are black (a light that did not fire, a capped lens) instead of refusing them.")
    ] = False,
    allow_saturated: Annotated[
        bool, typer.Option(help="Use images that are almost entirely at full scale (overexposed) instead of refusing them.")
    ] = False,
    overwrite: Annotated[bool, typer.Option(help="Replace an existing output folder.")] = False,
) -> None:
    """Recover albedo, normal and height maps from photographs under known lights."""
    from selvedge.capture.formats import detect_format
    from selvedge.capture.pipeline import run_capture

    existed = output.exists()

    def outcome() -> str:
        if not existed and output.exists():
            return f"the maps were already complete in {output}"
        return f"nothing was written; {output} is unchanged" if existed else "nothing was written"

    _Activity.set(f"capturing {folder}", outcome)
    out.print(f"reading {folder} ({detect_format(folder)} layout)")
    with _progress_bar() as bar:
        result = run_capture(
            folder,
            output,
            method=method,
            integration_method=integration,
            max_pixels=max_pixels,
            overwrite=overwrite,
            progress=_RichProgress(bar),
            color_space=color_space,
            flatten=flatten,
            outside_files=True,
            allow_dark=allow_dark,
            allow_saturated=allow_saturated,
        )
    _Activity.set("")
    for warning in result.warnings:
        console.print(f"[yellow]warning:[/] {warning}", markup=True, highlight=False)
    record = result.record
    stats = record["statistics"]
    out.print(
        f"{record['method']} on {len(record['lights'])} images, {record['image_size']['width']}x"
        f"{record['image_size']['height']}: median residual {stats['residual_median']:.2%}, "
        f"{record['elapsed_s']:.2f} s"
    )
    out.print(f"maps:   {result.output}")
    out.print(f"report: {result.output / 'report.html'}")


@app.command()
def integrate(
    normal_map: Annotated[Path, typer.Argument(help="Normal map (OpenGL convention), e.g. normal.png.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Height map to write (float32 TIFF).")],
    mask: Annotated[Optional[Path], typer.Option(help="Mask image (non-zero = inside).")] = None,
    method: Annotated[str, typer.Option(help="fc, dct or masked (default masked with --mask, else dct).")] = "",
) -> None:
    """Integrate a normal map into a height map (pixel units, median 0)."""
    from selvedge.capture.integration import METHODS, gradients_from_normals, integrate_gradients
    from selvedge.files import atomic_file
    from selvedge.maps.encoding import decode_normals
    from selvedge.maps.io import read_image, write_tiff

    chosen = method or ("masked" if mask is not None else "dct")
    if chosen not in METHODS:
        fail(f"unknown method {chosen!r}; use one of {', '.join(METHODS)}")
    if chosen == "masked" and mask is None:
        fail("--method masked needs --mask")
    if output.suffix.lower() not in (".tif", ".tiff"):
        fail(f"{output}: the height map is written as float32 TIFF; name it .tif")
    image = read_image(normal_map)
    if image.ndim != 3:
        fail(f"{normal_map}: a normal map must be an RGB image, this one is grey")
    normals = decode_normals(image)
    region = None
    if mask is not None:
        mask_image = read_image(mask)
        region = (mask_image > 0) if mask_image.ndim == 2 else np.any(mask_image > 0, axis=2)
        if region.shape != normals.shape[:2]:
            fail(f"{mask}: mask is {region.shape[1]}x{region.shape[0]}, the normal map {normals.shape[1]}x{normals.shape[0]}")
    region_valid = np.isfinite(normals).all(axis=2)
    region = region_valid if region is None else (region & region_valid)
    p, q = gradients_from_normals(np.nan_to_num(normals, nan=0.0), mask=region)
    with console.status(f"Integrating {normals.shape[1]}x{normals.shape[0]} normals ({chosen})"):
        height = integrate_gradients(p, q, method=chosen, mask=None if chosen != "masked" and region.all() else region)
    with atomic_file(output) as staging:
        write_tiff(staging, height)
    finite = height[np.isfinite(height)]
    out.print(f"{chosen}: height {finite.min():.3f} .. {finite.max():.3f} px -> {output}")


def _read_lights_file(path: Path) -> tuple[np.ndarray, list[str]]:
    """Lights from a capture folder, capture.toml, light_directions.txt, .lp or plain 'x y z' rows."""
    from selvedge.capture import formats

    if path.is_dir():
        spec = formats.read_capture_folder(path)
        return spec.directions, spec.names
    if not path.is_file():
        raise InputError(f"{path}: file not found")
    if path.name == "capture.toml":
        spec = formats.read_capture_toml(path.parent)
        return spec.directions, spec.names
    if path.suffix.lower() == ".lp":
        spec = formats.read_lp_file(path)
        return spec.directions, spec.names
    rows = formats.read_number_rows(path, 3)
    return rows, [f"light {k + 1}" for k in range(len(rows))]


def _assessment_table(assessment, title: str) -> Table:
    table = Table(title=title, show_header=True, header_style="bold")
    table.add_column("figure")
    table.add_column("value", justify="right")
    table.add_row("lights", str(assessment.count))
    table.add_row("noise amplification", f"{assessment.noise_amplification:.4f}")
    table.add_row("ideal for this count (3/sqrt K)", f"{assessment.ideal_amplification:.4f}")
    table.add_row("efficiency", f"{assessment.efficiency:.1%}")
    table.add_row("condition number", f"{assessment.condition_number:.3f}")
    x, y, z = assessment.axis_noise
    table.add_row("noise per axis x / y / z", f"{x:.3f} / {y:.3f} / {z:.3f}")
    table.add_row("closest pair of lights", f"{assessment.min_separation:.1f}°")
    return table


@lights_app.command("check")
def lights_check(
    file: Annotated[Path, typer.Argument(help="Capture folder, capture.toml, light_directions.txt, .lp or 'x y z' rows.")],
    json_output: Annotated[bool, typer.Option("--json", help="Print the assessment as JSON.")] = False,
) -> None:
    """Assess a light layout: noise amplification, condition number, warnings."""
    from selvedge.capture.planning import assess_layout

    directions, names = _read_lights_file(file)
    assessment = assess_layout(directions, names=names)
    if json_output:
        out.print_json(json.dumps(assessment.to_dict(), default=_to_plain))
        return
    out.print(_assessment_table(assessment, f"Light layout of {file}"))
    for warning in assessment.warnings:
        out.print(f"warning: {warning}", highlight=False)
    if not assessment.warnings:
        out.print("no warnings")


@lights_app.command("plan")
def lights_plan(
    count: Annotated[int, typer.Option(help="Number of lights.")],
    slant: Annotated[float, typer.Option(help="Slant of every light, degrees from the camera axis.")],
    tilt_offset: Annotated[float, typer.Option(help="Tilt of the first light, degrees.")] = 0.0,
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="Write the layout as light_directions.txt rows.")] = None,
) -> None:
    """Plan an evenly spaced ring of lights and show its figures."""
    from selvedge.capture.lights import tilt_slant_from_direction
    from selvedge.capture.planning import OPTIMAL_RING_SLANT, assess_layout, compare_three_light_spacings, plan_lights
    from selvedge.files import atomic_file

    lights = plan_lights(count, slant=slant, tilt_offset=tilt_offset)
    assessment = assess_layout(lights)
    tilts, slants = tilt_slant_from_direction(lights)
    table = Table(title=f"{count} lights at slant {slant:g}°", header_style="bold")
    for column in ("light", "tilt °", "slant °", "x", "y", "z"):
        table.add_column(column, justify="right")
    for k, (light, t, s) in enumerate(zip(lights, tilts, slants, strict=True), start=1):
        table.add_row(str(k), f"{t:.1f}", f"{s:.1f}", *(f"{v:.6f}" for v in light))
    out.print(table)
    out.print(_assessment_table(assessment, "Figures"))
    for warning in assessment.warnings:
        out.print(f"warning: {warning}", highlight=False)
    out.print(f"the noise-optimal slant for a ring is {OPTIMAL_RING_SLANT:.2f}°")
    if count == 3:
        spacings = compare_three_light_spacings(slant=slant)
        a120, a90 = spacings["120"], spacings["90"]
        out.print(
            f"three lights at 120° spacing: noise amplification {a120.noise_amplification:.4f}, "
            f"condition {a120.condition_number:.3f}; at 90° spacing: {a90.noise_amplification:.4f}, "
            f"condition {a90.condition_number:.3f} — 120° is better"
        )
    if output is not None:
        with atomic_file(output) as staging:
            staging.write_text("".join(f"{x:.9f} {y:.9f} {z:.9f}\n" for x, y, z in lights))
        out.print(f"wrote {output}")


@app.command()
def synth(
    output: Annotated[Path, typer.Argument(help="Capture folder to create.")],
    kind: Annotated[str, typer.Option(help="Surface: jersey, rib, plain, twill, satin, basket.")] = "jersey",
    size: Annotated[int, typer.Option(help="Image width and height in pixels.")] = 256,
    lights: Annotated[int, typer.Option(help="Number of lights (a ring).")] = 8,
    slant: Annotated[float, typer.Option(help="Slant of the lights, degrees.")] = 45.0,
    lights_file: Annotated[
        Optional[Path], typer.Option(help="Use these lights instead of a ring ('x y z' rows, .lp, capture folder).")
    ] = None,
    specular: Annotated[float, typer.Option(help="Specular strength (0 = Lambertian).")] = 0.0,
    shadows: Annotated[bool, typer.Option(help="Render cast shadows.")] = False,
    noise: Annotated[float, typer.Option(help="Gaussian noise, fraction of full scale.")] = 0.0,
    colours: Annotated[Optional[str], typer.Option(help="Yarn colours, comma-separated sRGB hex (e.g. 1f3a5f,c8b273).")] = None,
    seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
    pixel_size: Annotated[float, typer.Option(help="Size of a pixel on the swatch, mm.")] = 0.05,
    near_lights: Annotated[
        Optional[float],
        typer.Option(help="Near LEDs at this distance (mm) from the swatch centre, in the same directions, "
                     "with inverse-square falloff; default distant lights."),
    ] = None,
    led_anisotropy: Annotated[float, typer.Option(help="LED emission cos power (0: isotropic); near lights only.")] = 0.0,
    vignetting: Annotated[float, typer.Option(help="Lens vignetting: fraction of light lost in the corners.")] = 0.0,
    ambient: Annotated[float, typer.Option(help="Ambient light (fraction of a light's), in every image.")] = 0.0,
    dark_frame: Annotated[bool, typer.Option(help="Also write the frame with the lights off (dark.png).")] = False,
    bit_depth: Annotated[int, typer.Option(help="Bits per sample of the photographs: 8 or 16.")] = 16,
    color_space: Annotated[str, typer.Option(help="Encoding of the photographs: linear or srgb (tagged in the files).")] = "linear",
    image_format: Annotated[str, typer.Option("--format", help="png, or jpeg / jpeg:QUALITY (8-bit, lossy).")] = "png",
    calibration_shots: Annotated[
        bool, typer.Option(help="Also shoot chrome and matte spheres and a white card under the same lights "
                           "(calibration/), for selvedge calibrate; capture.toml then reads calib.toml.")
    ] = False,
    overwrite: Annotated[bool, typer.Option(help="Replace an existing folder.")] = False,
) -> None:
    """Synthesise a textile capture folder with ground truth (for demos and tests)."""
    from selvedge.capture.lights import NearLights
    from selvedge.synth import KINDS, default_lights, synthesize

    if kind not in KINDS:
        fail(f"unknown kind {kind!r}; use one of {', '.join(KINDS)}")
    if not 16 <= size <= 8192:
        fail(f"--size {size} is out of range; use 16 to 8192 pixels")
    if bit_depth not in (8, 16):
        fail(f"--bit-depth {bit_depth}: use 8 or 16")
    if image_format.startswith("jp") and bit_depth != 8:
        bit_depth = 8  # JPEG holds 8 bits: the only depth it can be
    directions = _read_lights_file(lights_file)[0] if lights_file is not None else default_lights(lights, slant=slant)
    rig = directions
    if near_lights is not None:
        if not near_lights > 0:
            fail(f"--near-lights {near_lights:g}: give the LEDs' distance from the swatch centre in mm, > 0")
        unit = directions / np.linalg.norm(directions, axis=1, keepdims=True)
        rig = NearLights(unit * near_lights, anisotropy=np.full(len(unit), led_anisotropy))
    with _progress_bar() as bar:
        path = synthesize(
            output,
            kind=kind,
            size=(size, size),
            lights=rig,
            specular=specular,
            cast_shadows=shadows,
            noise=noise,
            ambient=ambient,
            colours=colours.split(",") if colours else None,
            seed=seed,
            pixel_size_mm=pixel_size,
            bit_depth=bit_depth,
            vignetting=vignetting,
            color_space=color_space,
            image_format=image_format,
            dark_frame=dark_frame,
            calibration_shots=calibration_shots,
            progress=_SynthProgress(bar),
            overwrite=overwrite,
        )
    out.print(f"synthetic {kind} capture: {path}")
    if calibration_shots:
        extra = f" --pixel-size {pixel_size:g}"
        out.print("calibrate, then capture:")
        out.print(f"  selvedge calibrate {path / 'calibration' / 'chrome'} --card {path / 'calibration' / 'card'}"
                  f"{extra} -o {path / 'calib.toml'}")
        out.print(f"  selvedge capture {path} -o {path}-maps")


@app.command()
def demo(
    output: Annotated[Path, typer.Argument(help="Folder for the demo's captures and catalogue.")] = Path("demo-out"),
    serve_after: Annotated[bool, typer.Option("--serve/--no-serve", help="Serve the catalogue when built.")] = True,
    port: Annotated[int, typer.Option(help="Port to serve on.")] = 8000,
    size: Annotated[int, typer.Option(help="Swatch size in pixels.")] = 256,
) -> None:
    """Build a catalogue of 15 synthetic knit and woven swatches, then serve it."""
    from selvedge.demo import build_demo

    def captured(method: str, truth: float | None, report: Path) -> None:
        out.print(
            f"capture engine: {method} solve, mean normal error vs ground truth {truth:.2f}°; "
            f"report: {report.resolve()}"
        )

    result = build_demo(output, size=size, progress=_progress_part, captured=captured)
    out.print(f"catalogue: {result.catalogue.resolve()} ({result.count} samples)")
    if serve_after:
        from selvedge.server import run
        from selvedge.server.settings import Settings

        out.print(f"open http://127.0.0.1:{port}/ (API: http://127.0.0.1:{port}/api/samples, docs: /docs); Ctrl-C stops")
        run(Settings(catalogue=result.catalogue, port=port))


@app.command()
def ingest(
    folders: Annotated[list[Path], typer.Argument(help="Capture folders to add.")],
    catalogue: CatalogueOption = Path("catalogue"),
    database_url: DatabaseOption = None,
    blob_url: BlobOption = None,
    name: Annotated[Optional[str], typer.Option(help="Sample name (one folder only).")] = None,
    meta: Annotated[Optional[list[str]], typer.Option("--meta", help="Metadata key=value (repeatable).")] = None,
    pixel_size: Annotated[Optional[float], typer.Option(help="Pixel size in mm, for captures that lack it.")] = None,
    method: Annotated[Optional[str], typer.Option(help="Solver: ls or robust.")] = None,
    scheduler: Annotated[Optional[str], typer.Option(
        envvar="DASK_SCHEDULER_ADDRESS", metavar="local|tcp://HOST:PORT",
        help="Run the captures as Dask tasks: 'local' starts worker processes here, an address connects "
             "to a running cluster. A failed capture does not stop the batch.")] = None,
    workers: Annotated[Optional[int], typer.Option(
        help="Worker processes of --scheduler local (default: the cores), one capture at a time each.")] = None,
    memory_limit: Annotated[str, typer.Option(
        help="Memory of each local worker, e.g. 2GB (default auto: the machine's memory shared equally).")] = "auto",
) -> None:
    """Capture folders and add them to the catalogue (identical captures are not added twice)."""
    from selvedge.catalogue.ingest import ingest_capture
    from selvedge.catalogue.metadata import normalise_metadata, parse_meta_options
    from selvedge.catalogue.store import open_catalogue

    if name is not None and len(folders) > 1:
        fail("--name names one sample; give one folder with it, or set names in each capture.toml")
    metadata = parse_meta_options(meta or [])
    normalise_metadata(metadata)  # refuse bad values before any work
    if scheduler is None and (workers is not None or memory_limit != "auto"):
        fail("--workers and --memory-limit size a Dask cluster; give --scheduler local with them")
    if scheduler is not None:
        from selvedge.batchcli import ingest_batch

        ingest_batch(folders, catalogue=catalogue, database_url=database_url, blob_url=blob_url, scheduler=scheduler,
                     workers=workers, memory_limit=memory_limit, name=name, metadata=metadata, pixel_size=pixel_size,
                     method=method)
        return
    # What an interruption reports: the folders done, the one it stopped (whose
    # ingest leaves nothing: the catalogue removes what it had placed), the rest.
    done_added: list[str] = []
    done_existing: list[str] = []
    current: list[int] = []  # the index of the folder being ingested

    def outcome() -> str:
        parts = [f"added: {', '.join(done_added) if done_added else 'none'}"]
        if done_existing:
            parts.append(f"already in: {', '.join(done_existing)}")
        if current:
            parts.append(f"{folders[current[0]].name} left nothing")
            rest = folders[current[0] + 1:]
            if rest:
                parts.append(f"not started: {', '.join(f.name for f in rest)}")
        return "; ".join(parts)

    _Activity.set(f"opening the catalogue {catalogue}", outcome)
    store = open_catalogue(catalogue, url=database_url, blob_url=blob_url)
    added = skipped = 0
    try:
        with _progress_bar() as bar:
            task = bar.add_task("Ingesting", total=len(folders))
            for index, folder in enumerate(folders):
                current[:] = [index]
                _Activity.set(f"ingesting {folder.name}", outcome)
                result = ingest_capture(
                    store, folder, name=name, metadata=metadata, pixel_size_mm=pixel_size, method=method,
                    outside_files=True,
                )
                current.clear()
                if result.created:
                    added += 1
                    done_added.append(folder.name)
                    out.print(f"added   {result.sample_id}  {result.name}")
                else:
                    skipped += 1
                    done_existing.append(folder.name)
                    out.print(f"exists  {result.sample_id}  {result.name} (same capture, not added again)")
                for warning in result.warnings:
                    console.print(f"[yellow]warning:[/] {folder.name}: {warning}", markup=True, highlight=False)
                bar.advance(task)
        _Activity.set(f"closing the catalogue {catalogue}", outcome)
    finally:
        store.close()
    _Activity.set("")
    out.print(f"{added} added, {skipped} already in {catalogue}")


@app.command()
def export(
    sample_id: Annotated[str, typer.Argument(metavar="ID", help="The sample's id.")],
    output: Annotated[Path, typer.Option("--output", "-o", help="File to write (for u3m: a .zip, else a folder).")],
    # The help comes from the format registry (a light module: nothing heavy is imported for it).
    fmt: Annotated[str, typer.Option("--format", help="Format: " + __import__(
        "selvedge.interchange.formats", fromlist=["formats_help"]).formats_help() + ".")] = "zip",
    resolution: Annotated[str, typer.Option("--resolution", help="Resolution: " + __import__(
        "selvedge.interchange.formats", fromlist=["resolution_help"]).resolution_help() + ".")] = "full",
    catalogue: CatalogueOption = Path("catalogue"),
    database_url: DatabaseOption = None,
    blob_url: BlobOption = None,
) -> None:
    """Export a sample for graphics and fashion-3D tools (with its repeat, licence and provenance)."""
    from selvedge.catalogue.store import open_catalogue
    from selvedge.interchange.exports import export_sample
    from selvedge.interchange.formats import FORMATS, RESOLUTIONS

    if fmt not in FORMATS:
        fail(f"--format {fmt!r} is not a format; use one of {', '.join(FORMATS)}")
    if resolution not in RESOLUTIONS:
        fail(f"--resolution {resolution!r} is not a resolution; use one of {', '.join(RESOLUTIONS)}")
    store = open_catalogue(catalogue, url=database_url, blob_url=blob_url, create=False)
    try:
        written = export_sample(store, sample_id, fmt=fmt, output=output, resolution=resolution)
    finally:
        store.close()
    what = "U3M folder" if written.is_dir() else FORMATS[fmt].label
    out.print(f"wrote {written} ({what}, {resolution})")


@app.command("import")
def import_(
    files: Annotated[list[Path], typer.Argument(
        metavar="FILE...", help="Map bundles (.zip), U3MA archives or U3M folder zips; an export of this catalogue "
                                "(any format, a .glb too) is recognised as the sample it came from.")],
    catalogue: CatalogueOption = Path("catalogue"),
    database_url: DatabaseOption = None,
    blob_url: BlobOption = None,
    name: Annotated[Optional[str], typer.Option(help="Sample name (one file only).")] = None,
    meta: Annotated[Optional[list[str]], typer.Option("--meta", help="Metadata key=value (repeatable).")] = None,
) -> None:
    """Add samples from ready maps made elsewhere (a map bundle or a U3MA); importing again finds them."""
    from selvedge.catalogue.metadata import normalise_metadata, parse_meta_options
    from selvedge.catalogue.store import open_catalogue
    from selvedge.interchange.imports import import_file

    if name is not None and len(files) > 1:
        fail("--name names one sample; give one file with it")
    metadata = parse_meta_options(meta or [])
    normalise_metadata(metadata)
    store = open_catalogue(catalogue, url=database_url, blob_url=blob_url)
    try:
        for path in files:
            result = import_file(store, path, name=name, metadata=metadata)
            if result.created:
                out.print(f"added   {result.sample_id}  {result.name}")
            elif result.found == "export":
                out.print(f"exists  {result.sample_id}  {result.name} (already there: {path.name} was exported "
                          "from it, not added again)")
            else:
                out.print(f"exists  {result.sample_id}  {result.name} (this file was imported before, not added "
                          "again)")
    finally:
        store.close()


@app.command()
def serve(
    catalogue: CatalogueOption = Path("catalogue"),
    database_url: DatabaseOption = None,
    blob_url: BlobOption = None,
    host: Annotated[str, typer.Option(help="Address to listen on.")] = "127.0.0.1",
    port: Annotated[int, typer.Option(help="Port to listen on.")] = 8000,
    workers: Annotated[int, typer.Option(help="Server processes (use about one per core on a busy server).")] = 1,
    blob_redirect: Annotated[bool, typer.Option(
        "--blob-redirect", envvar="SELVEDGE_BLOB_REDIRECT",
        help="With the blobs in an object store, answer /files with a redirect to a presigned URL.")] = False,
) -> None:
    """Serve the catalogue's HTTP API (and web pages) until interrupted."""
    from selvedge.server import run
    from selvedge.server.settings import Settings

    if not 1 <= port <= 65535:
        fail(f"--port {port} is not a port number (1-65535)")
    if not 1 <= workers <= 64:
        fail(f"--workers {workers} is out of range; give 1 to 64 processes")
    settings = Settings(catalogue=catalogue, database_url=database_url, blob_url=blob_url, blob_redirect=blob_redirect,
                        host=host, port=port, workers=workers)
    out.print(f"serving {catalogue} on http://{host}:{port}/  (API docs: http://{host}:{port}/docs)")
    run(settings)


@app.command()
def gc(catalogue: CatalogueOption = Path("catalogue"), database_url: DatabaseOption = None,
       blob_url: BlobOption = None) -> None:
    """Remove stored files no sample references (e.g. left by crashes of older versions)."""
    from selvedge.catalogue.store import open_catalogue

    if not catalogue.is_dir():
        fail(f"{catalogue}: no catalogue folder there; give --catalogue DIR")
    store = open_catalogue(catalogue, url=database_url, blob_url=blob_url, create=False)
    try:
        removed = store.collect_garbage()
    finally:
        store.close()
    out.print(f"{removed} unreferenced file(s) removed from {catalogue}")


@app.command()
def licence(
    default: Annotated[Optional[str], typer.Option(
        "--default", help="Set the catalogue's default licence (an SPDX identifier: CC0-1.0, CC-BY-4.0, ... or "
                          "'proprietary'); samples without a licence of their own are under it.")] = None,
    catalogue: CatalogueOption = Path("catalogue"),
    database_url: DatabaseOption = None,
    blob_url: BlobOption = None,
) -> None:
    """Show or set the catalogue's default licence, and list the licences a sample may carry."""
    from selvedge.catalogue import licences

    with _catalogue_session(catalogue, database_url, blob_url, create=False) as session:
        if default is not None:
            identifier = licences.set_default_licence(session, default)
            out.print(f"default licence of {catalogue}: {identifier} ({licences.licence(identifier).name})")
            return
        current = licences.default_licence(session)
    out.print(f"default licence of {catalogue}: {current} ({licences.licence(current).name})")
    for item in licences.LICENCES:
        out.print(f"  {item.id:<24} {item.name}")
    out.print("set a sample's own with --meta licence=ID at ingest, or PATCH /api/samples/ID {\"licence\": ...}")


@contextmanager
def _catalogue_session(catalogue: Path, database_url: str | None, blob_url: str | None, *, create: bool = True):
    """A database session on the catalogue; the catalogue is closed when the block ends."""
    from selvedge.catalogue.store import open_catalogue

    store = open_catalogue(catalogue, url=database_url, blob_url=blob_url, create=create)
    try:
        with store.session() as session:
            yield session
    finally:
        store.close()


@token_app.command("create")
def token_create(
    name: Annotated[str, typer.Option(help="Who or what uses the token.")] = "default",
    expires_days: Annotated[
        Optional[float],
        typer.Option("--expires-days", metavar="DAYS",
                     help="Days until the token stops working (default: never; revoke it to end it)."),
    ] = None,
    catalogue: CatalogueOption = Path("catalogue"),
    database_url: DatabaseOption = None,
    blob_url: BlobOption = None,
) -> None:
    """Create a bearer token for writes; it is printed once, keep it."""
    from selvedge.catalogue.tokens import MAX_EXPIRES_DAYS, create_token

    if expires_days is not None and not (np.isfinite(expires_days) and 0 < expires_days <= MAX_EXPIRES_DAYS):
        fail(f"--expires-days {expires_days:g} is out of range; give more than 0 and at most {MAX_EXPIRES_DAYS} "
             "days, or leave it out for a token that does not expire")
    with _catalogue_session(catalogue, database_url, blob_url) as session:
        token = create_token(session, name=name, expires_days=expires_days)
    out.print(token)


def _token_time(moment) -> str | None:
    from selvedge.catalogue.tokens import as_utc

    return None if moment is None else as_utc(moment).replace(microsecond=0).isoformat().replace("+00:00", "Z")


@token_app.command("list")
def token_list(
    json_output: Annotated[bool, typer.Option("--json", help="Print the tokens as JSON.")] = False,
    catalogue: CatalogueOption = Path("catalogue"),
    database_url: DatabaseOption = None,
    blob_url: BlobOption = None,
) -> None:
    """List every token: id, name, times and state (never the token: only its digest is stored)."""
    from rich.text import Text

    from selvedge.catalogue.tokens import list_tokens, revoked_at, token_state

    with _catalogue_session(catalogue, database_url, blob_url, create=False) as session:
        rows = [{"id": row.id, "name": row.name, "created_at": _token_time(row.created_at),
                 "expires_at": _token_time(row.expires_at), "last_used_at": _token_time(row.last_used_at),
                 "revoked_at": _token_time(revoked_at(row)), "state": token_state(row)}
                for row in list_tokens(session)]
    if json_output:
        out.print_json(json.dumps(rows))
        return
    if not rows:
        out.print(f"no tokens in {catalogue}; create one with 'selvedge token create --name NAME'", markup=False)
        return
    table = Table(title=Text(f"{len(rows)} token(s) in {catalogue}"), header_style="bold")
    for column in ("id", "name", "created", "expires", "last used", "revoked", "state"):
        table.add_column(column, justify="right" if column == "id" else "left", no_wrap=column != "name")
    for row in rows:
        revoked = "no" if row["state"] != "revoked" else (row["revoked_at"] or "yes")
        cells = (row["id"], row["name"], row["created_at"] or "", row["expires_at"] or "never",
                 row["last_used_at"] or "never", revoked, row["state"])
        table.add_row(*(Text(str(cell)) for cell in cells))  # Text: a name is never read as markup
    # One row per token, even in a log or a narrow pipe.
    Console(soft_wrap=True, highlight=False, width=max(out.width, 120)).print(table)


@token_app.command("revoke")
def token_revoke(
    ref: Annotated[str, typer.Argument(metavar="ID_OR_NAME", help="The token's id or name (see 'selvedge token list').")],
    catalogue: CatalogueOption = Path("catalogue"),
    database_url: DatabaseOption = None,
    blob_url: BlobOption = None,
) -> None:
    """Revoke a token: the API refuses it from then on (401 invalid_token)."""
    from selvedge.catalogue.tokens import revoke_token

    with _catalogue_session(catalogue, database_url, blob_url, create=False) as session:
        done = revoke_token(session, ref)
    when = f" on {_token_time(done.revoked_at)}" if done.revoked_at is not None else ""
    if done.already:
        out.print(f"token {done.id} ({done.name}) was already revoked{when}; nothing changed", markup=False)
    else:
        out.print(f"revoked token {done.id} ({done.name}); the API refuses it from now on", markup=False)


def _parse_sphere(text: str) -> tuple[float, float, float]:
    parts = [p.strip() for p in text.split(",")]
    try:
        cx, cy, r = (float(p) for p in parts)
    except ValueError:
        fail(f"--sphere {text!r} is not cx,cy,r; give the circle in pixels, e.g. --sphere 1520,980,210")
    if not (np.isfinite([cx, cy, r]).all() and r > 0):
        fail(f"--sphere {text!r}: the radius must be positive and every number finite")
    return cx, cy, r


@app.command()
def calibrate(
    chrome: Annotated[
        list[Path],
        typer.Argument(metavar="CHROME...", help="Chrome-sphere photographs: a folder (name order = light order) or the files in light order."),
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="Calibration file to write (.toml); report and flat fields go beside it.")],
    sphere: Annotated[
        Optional[list[str]], typer.Option("--sphere", help="A chrome sphere's circle cx,cy,r in pixels (repeatable); default: found automatically.")
    ] = None,
    sphere_mask: Annotated[Optional[Path], typer.Option(help="Mask image, non-zero on the chrome spheres.")] = None,
    second: Annotated[
        Optional[Path], typer.Option(help="Folder of the same lights with the sphere(s) moved: more rays for positions.")
    ] = None,
    matte: Annotated[Optional[Path], typer.Option(help="Folder of matte-sphere photographs: relative RGB intensities.")] = None,
    card: Annotated[
        Optional[Path], typer.Option(help="Folder of white-card photographs: intensities and flat fields.")
    ] = None,
    pixel_size: Annotated[
        Optional[float], typer.Option("--pixel-size", help="Pixel size on the swatch plane, mm (needed for positions).")
    ] = None,
    camera_distance: Annotated[
        Optional[float], typer.Option("--camera-distance", help="Camera height above the swatch, mm (default orthographic).")
    ] = None,
    sphere_z: Annotated[
        Optional[float], typer.Option("--sphere-z", help="Height of the sphere centres, mm (default: resting on the swatch).")
    ] = None,
    color_space: Annotated[
        Optional[str],
        typer.Option(help="srgb, linear or auto (default auto: the files' tags, else srgb for 8-bit, linear for 16-bit/float)."),
    ] = None,
    max_pixels: Annotated[int, typer.Option(help="Refuse images with more pixels than this.")] = 100_000_000,
    overwrite: Annotated[bool, typer.Option(help="Replace an existing calibration file, report and flat fields.")] = False,
) -> None:
    """Calibrate the lights from chrome-sphere photographs (and a matte sphere or white card)."""
    from selvedge.capture.calibrate import run_calibration
    from selvedge.capture.lights import tilt_slant_from_direction

    if color_space is not None and color_space not in ("srgb", "linear", "auto"):
        fail(f"--color-space {color_space!r}: use srgb, linear or auto")
    source: Path | list[Path]
    if len(chrome) == 1:
        source = chrome[0]
    elif any(p.is_dir() for p in chrome):
        fail("give one folder of chrome photographs or a list of files, not several folders")
    else:
        source = list(chrome)
    circles = [_parse_sphere(s) for s in sphere] if sphere else None
    with _progress_bar() as bar:
        result = run_calibration(
            source,
            output,
            spheres=circles,
            sphere_mask=sphere_mask,
            second=second,
            matte=matte,
            card=card,
            pixel_size_mm=pixel_size,
            camera_distance_mm=camera_distance,
            sphere_z_mm=sphere_z,
            color_space=color_space,
            max_pixels=max_pixels,
            overwrite=overwrite,
            progress=_RichProgress(bar),
        )
    for warning in result.warnings:
        console.print(f"[yellow]warning:[/] {warning}", markup=True, highlight=False)
    for light in result.lights:
        for warning in light.warnings:
            console.print(f"[yellow]warning:[/] {light.name}: {warning}", markup=True, highlight=False)
    calib = result.calibration
    tilts, slants = tilt_slant_from_direction(calib.directions)
    table = Table(title=None, box=None, pad_edge=False)
    for column in ("light", "tilt", "slant", "confidence") + (("position mm", "miss mm") if calib.near is not None else ()) + (
        ("intensity",) if calib.intensities is not None else ()
    ):
        table.add_column(column, justify="left" if column == "light" else "right", no_wrap=True)
    for k, name in enumerate(calib.names):
        row = [name, f"{round(float(tilts[k]), 1) % 360:.1f}°", f"{slants[k]:.1f}°", f"{calib.confidence[k]:.2f}"]
        if calib.near is not None:
            miss = "" if calib.miss_mm is None else f"{calib.miss_mm[k]:.3f}"
            row += [" ".join(f"{round(float(v), 1) + 0.0:.1f}" for v in calib.near.positions[k]), miss]
        if calib.intensities is not None:
            row.append(" ".join(f"{v:.3f}" for v in calib.intensities[k]))
        table.add_row(*row)
    # One row per light, even in a log or a narrow pipe.
    Console(soft_wrap=True, highlight=False, width=max(out.width, 110)).print(table)
    kind = "near lights (positions)" if calib.near is not None else "distant lights (directions)"
    out.print(
        f"{len(calib.names)} {kind} from {len(result.spheres)} sphere image(s), {calib.image_size[0]}x"
        f"{calib.image_size[1]}, {result.elapsed_s:.2f} s"
    )
    out.print(f"calibration: {result.path}")
    out.print(f"report:      {result.report}")


def _to_plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return str(value)


def _error_line(exc: BaseException) -> tuple[str, int]:
    """The one line and exit status for an exception that ends a command."""
    # Typer's usage errors (unknown option, missing argument, bad value) carry
    # exit code 2 and a message.
    if getattr(exc, "exit_code", None) == 2 and hasattr(exc, "format_message"):
        ctx = getattr(exc, "ctx", None)
        hint = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
        return " ".join(str(exc.format_message()).split()) + hint, 2
    if isinstance(exc, ValueError):  # InputError included
        return str(exc), 2
    if isinstance(exc, OSError):
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        return f"{where}{exc.strerror or exc}", 2
    if isinstance(exc, MemoryError):
        return "out of memory; process smaller images or use a machine with more memory", 1
    if isinstance(exc, KeyboardInterrupt):
        return "interrupted", 130
    # A bug, not a user error: still one line, never a traceback.
    return f"internal error ({type(exc).__name__}: {exc}); please report it", 1


def _interrupted_line(exc: Interrupted) -> str:
    return f"interrupted ({exc.name}){_Activity.describe()}"


def main() -> None:
    """Entry point: run the app; anything that ends it early is one line on stderr."""
    # A command reports problems in its own words: library warnings (NumPy's
    # floating-point ones above all) are never printed.
    warnings.simplefilter("ignore", RuntimeWarning)
    try:
        with _signals_raise():
            try:
                status = app(standalone_mode=False)
            except Interrupted as exc:
                sys.stderr.write(_interrupted_line(exc) + "\n")
                raise SystemExit(exc.status) from None
    except typer.Exit as exc:
        raise SystemExit(exc.exit_code) from None
    except typer.Abort:
        sys.stderr.write("error: aborted\n")
        raise SystemExit(130) from None
    except SystemExit:
        raise
    except Interrupted as exc:  # a signal that arrived while the line above was written
        raise SystemExit(exc.status) from None
    except BaseException as exc:
        message, status = _error_line(exc)
        sys.stderr.write(f"error: {message}\n")
        raise SystemExit(status) from None
    # Without standalone mode Typer returns the exit status of what it caught
    # (130 for a KeyboardInterrupt raised by code, not by our handler): keep it.
    if isinstance(status, int) and status:
        if status == 130:
            sys.stderr.write(f"interrupted{_Activity.describe()}\n")
        raise SystemExit(status)


if __name__ == "__main__":
    main()
