"""The virtual table scene a PTZ camera looks at: a page or a symbol chessboard on a table.

Frames are 640 x 480 views for any pan, tilt and zoom, rendered from high-resolution textures by
the plane-to-image homography of a camera turning about its optical centre (so any two views are
tied by x' = K' R K^-1 x), then lit (six lighting conditions), defocused, given sensor noise and
JPEG-compressed like a real camera's stream.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from vision.image_io import load_image, to_gray
from vision.ptz import geometry as g

LIGHTINGS: tuple[str, ...] = ("even", "dim", "bright", "gradient", "spotlight", "shadow")

TABLE_ALBEDO = 105
PAPER_ALBEDO = 232
INK_ALBEDO = 28


@dataclass(frozen=True)
class Board:
    """The calibration chessboard: squares in mm, random printed symbols on the white squares."""

    cols: int = 13
    rows: int = 13
    square_mm: float = 22.0
    seed: int = 7

    @property
    def width_mm(self) -> float:
        return self.cols * self.square_mm

    @property
    def height_mm(self) -> float:
        return self.rows * self.square_mm

    def is_white(self, col: int, row: int) -> bool:
        return (col + row) % 2 == 1

    def square_corners_mm(self, col: int, row: int) -> np.ndarray:
        """The square's four vertices in board mm (origin at the board's top-left, y down)."""
        s = self.square_mm
        return g.rect_corners(col * s, row * s, s, s)


def render_board_texture(board: Board, px_per_mm: float = 8.0) -> np.ndarray:
    """The board as a grey texture: black squares, white squares each holding a random symbol."""
    rng = np.random.default_rng(board.seed)
    s = round(board.square_mm * px_per_mm)
    tex = np.full((board.rows * s, board.cols * s), PAPER_ALBEDO, np.uint8)
    glyphs = "ABCDEFGHJKLMNPQRSTUVWXYZ23456789#@%&?"
    fonts = (cv2.FONT_HERSHEY_SIMPLEX, cv2.FONT_HERSHEY_DUPLEX, cv2.FONT_HERSHEY_TRIPLEX)
    for row in range(board.rows):
        for col in range(board.cols):
            x0, y0 = col * s, row * s
            if not board.is_white(col, row):
                tex[y0 : y0 + s, x0 : x0 + s] = INK_ALBEDO
                continue
            cell = np.full((s, s), PAPER_ALBEDO, np.uint8)
            for _ in range(int(rng.integers(1, 3))):
                text = "".join(rng.choice(list(glyphs), size=int(rng.integers(1, 3))))
                scale = float(rng.uniform(0.9, 1.8)) * s / 90
                thick = max(2, round(scale * 2.5))
                font = int(rng.choice(fonts))
                (tw, th), _ = cv2.getTextSize(text, font, scale, thick)
                mx, my = max(1, s - tw - s // 5), max(1, s - th - s // 5)
                org = (s // 10 + int(rng.integers(0, mx)), s // 10 + th + int(rng.integers(0, my)))
                cv2.putText(cell, text, org, font, scale, INK_ALBEDO, thick, cv2.LINE_AA)
            if rng.random() < 0.6:
                centre = (
                    int(rng.integers(s // 4, 3 * s // 4)),
                    int(rng.integers(s // 4, 3 * s // 4)),
                )
                cv2.circle(cell, centre, int(rng.integers(s // 14, s // 7)), INK_ALBEDO, -1)
            angle = float(rng.uniform(-25, 25))
            rot = cv2.getRotationMatrix2D((s / 2, s / 2), angle, 1.0)
            cell = np.asarray(cv2.warpAffine(cell, rot, (s, s), borderValue=PAPER_ALBEDO))
            # Keep a clean white rim so the square's edges stay straight for the Hough lines.
            rim = max(2, s // 12)
            cell[:rim, :] = cell[-rim:, :] = PAPER_ALBEDO
            cell[:, :rim] = cell[:, -rim:] = PAPER_ALBEDO
            tex[y0 : y0 + s, x0 : x0 + s] = cell
    return tex


def page_texture(image: np.ndarray) -> np.ndarray:
    """A page image as printed paper: ink and paper albedos instead of pure black and white."""
    gray = to_gray(image).astype(np.float32) / 255.0
    return (INK_ALBEDO + gray * (PAPER_ALBEDO - INK_ALBEDO)).astype(np.uint8)


def guess_px_per_mm(image: np.ndarray) -> float:
    """Scans of 2000 px or more are 300 dpi pages; smaller images are screen-sized (100 dpi)."""
    return 300 / 25.4 if max(image.shape[:2]) >= 2000 else 100 / 25.4


@dataclass
class _Layer:
    pyramid: list[np.ndarray]
    px_per_mm: float
    top_left_mm: tuple[float, float]  # table (X, Y) of the texture's top-left pixel

    def texture_to_plane(self, level: int) -> np.ndarray:
        s = self.px_per_mm / (2**level)
        x0, y0 = self.top_left_mm
        return np.array([[1 / s, 0, x0], [0, -1 / s, y0], [0, 0, 1]], dtype=np.float64)


def _pyramid(texture: np.ndarray, levels: int = 6) -> list[np.ndarray]:
    out = [texture]
    for _ in range(levels):
        if min(out[-1].shape[:2]) < 64:
            break
        out.append(cv2.pyrDown(out[-1]))
    return out


@dataclass
class CameraEffects:
    """What the camera adds: defocus blur, sensor noise, JPEG compression."""

    defocus_sigma_px: float = 0.7
    noise_sigma: float = 2.5
    jpeg_quality: int = 85


@dataclass
class Scene:
    """A table with the chessboard (calibration) or a page (reading) centred at the origin.

    The camera stands behind the near edge of the reading area, raised above the table, and
    looks down at it obliquely, as the paper's camera did.
    """

    board: Board = field(default_factory=Board)
    page: np.ndarray | None = None
    page_px_per_mm: float | None = None
    show_board: bool = True
    lighting: str = "even"
    effects: CameraEffects = field(default_factory=CameraEffects)
    camera_mm: tuple[float, float, float] = (0.0, -250.0, 400.0)
    # The pan-tilt base is mounted pitched down, so the views of the table stay within the
    # EVI-D100's +-25 degree tilt range.
    mount_pitch_deg: float = 58.0
    seed: int = 0
    _layers: list[_Layer] = field(default_factory=list, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.lighting not in LIGHTINGS:
            raise ValueError(f"unknown lighting {self.lighting!r}; choose from {LIGHTINGS}")
        if self.show_board:
            tex = render_board_texture(self.board)
            s = tex.shape[1] / self.board.width_mm
            self._layers.append(
                _Layer(_pyramid(tex), s, (-self.board.width_mm / 2, self.board.height_mm / 2))
            )
        if self.page is not None:
            tex = page_texture(self.page)
            s = self.page_px_per_mm or guess_px_per_mm(self.page)
            w_mm, h_mm = tex.shape[1] / s, tex.shape[0] / s
            self._layers.append(_Layer(_pyramid(tex), s, (-w_mm / 2, h_mm / 2)))

    @classmethod
    def for_page(cls, path: str | Path, lighting: str = "even", seed: int = 0) -> Scene:
        return cls(page=load_image(path), show_board=False, lighting=lighting, seed=seed)

    @property
    def camera_centre(self) -> np.ndarray:
        return np.array(self.camera_mm, dtype=np.float64)

    def board_to_plane(self) -> np.ndarray:
        """Board mm (top-left origin, y down) to table mm (origin at the centre, Y away)."""
        b = self.board
        return np.array(
            [[1, 0, -b.width_mm / 2], [0, -1, b.height_mm / 2], [0, 0, 1]], dtype=np.float64
        )

    def mount(self) -> np.ndarray:
        """World-to-base rotation of the pan-tilt head (pitched down by ``mount_pitch_deg``)."""
        a = math.radians(self.mount_pitch_deg)
        return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])

    def home_pose(self) -> tuple[float, float]:
        """Pan and tilt that aim the camera at the centre of the reading area."""
        return g.aim_at(self.mount() @ -self.camera_centre)

    def plane_to_image(self, pan_deg: float, tilt_deg: float, zoom: float) -> np.ndarray:
        r = g.rotation(pan_deg, tilt_deg) @ self.mount()
        return g.plane_to_image(g.intrinsics(zoom), r, self.camera_centre)

    def render(self, pan_deg: float, tilt_deg: float, zoom: float) -> np.ndarray:
        """One 640 x 480 BGR frame as the camera at this pose would deliver it."""
        h_plane = self.plane_to_image(pan_deg, tilt_deg, zoom)
        img = np.full((g.FRAME_H, g.FRAME_W), TABLE_ALBEDO, np.uint8)
        for layer in self._layers:
            # Sample from the pyramid level nearest the frame's scale so nothing aliases.
            jac = h_plane @ layer.texture_to_plane(0)
            centre = np.array([[layer.pyramid[0].shape[1] / 2, layer.pyramid[0].shape[0] / 2]])
            d = g.apply_h(jac, centre + np.array([[1, 0], [0, 1]])) - g.apply_h(jac, centre)
            scale = math.sqrt(abs(np.linalg.det(d)))
            level = int(
                np.clip(math.floor(-math.log2(max(scale, 1e-6))), 0, len(layer.pyramid) - 1)
            )
            m = h_plane @ layer.texture_to_plane(level)
            cv2.warpPerspective(
                layer.pyramid[level],
                m,
                (g.FRAME_W, g.FRAME_H),
                dst=img,
                flags=cv2.INTER_LINEAR,
                borderMode=cv2.BORDER_TRANSPARENT,
            )
        return self._expose(img, h_plane, (pan_deg, tilt_deg, zoom))

    def _expose(
        self, albedo: np.ndarray, h_plane: np.ndarray, pose: tuple[float, float, float]
    ) -> np.ndarray:
        key = f"{self.seed}:{self.lighting}:{pose[0]:.3f}:{pose[1]:.3f}:{pose[2]:.3f}"
        rng = np.random.default_rng(zlib.crc32(key.encode()))
        light, gain, flare = lighting_field(self.lighting, h_plane)
        e = self.effects
        signal = albedo.astype(np.float32) * light
        if e.defocus_sigma_px > 0:
            signal = cv2.GaussianBlur(signal, (0, 0), e.defocus_sigma_px)
        noise = rng.normal(0.0, 1.0, signal.shape).astype(np.float32)
        shot = np.sqrt(np.maximum(signal, 0) / 40.0)
        signal = (signal + noise * (e.noise_sigma + shot)) * gain + flare
        frame = np.clip(signal, 0, 255).astype(np.uint8)
        ok, data = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, e.jpeg_quality])
        if not ok:  # pragma: no cover - OpenCV always encodes a grey frame
            return np.asarray(cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR))
        return np.asarray(cv2.imdecode(data, cv2.IMREAD_COLOR))


def lighting_field(name: str, h_plane: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Light falling on the table at each pixel, the camera's auto-gain and the lens flare."""
    ys, xs = np.mgrid[0 : g.FRAME_H : 8, 0 : g.FRAME_W : 8].astype(np.float64)
    pts = g.apply_h(np.linalg.inv(h_plane), np.column_stack([xs.ravel(), ys.ravel()]))
    x_mm = pts[:, 0].reshape(xs.shape)
    y_mm = pts[:, 1].reshape(xs.shape)
    gain, flare = 1.0, 0.0
    if name == "even":
        light = np.ones_like(x_mm)
    elif name == "dim":
        # Little light: the auto-gain lifts the picture and the noise with it.
        light = np.full_like(x_mm, 0.28)
        gain = 2.6
    elif name == "bright":
        # Strong light: the paper saturates, the auto-exposure only partly holds it back, and
        # lens flare lifts the blacks.
        light = np.full_like(x_mm, 1.25)
        gain, flare = 0.9, 30.0
    elif name == "gradient":
        light = np.clip(0.3 + 0.9 * (x_mm + 160) / 320, 0.25, 1.25)
    elif name == "spotlight":
        r2 = (x_mm - 40) ** 2 + (y_mm - 30) ** 2
        light = 0.22 + 1.05 * np.exp(-r2 / (2 * 115.0**2))
    elif name == "shadow":
        # The soft shadow of an arm across the page.
        dist = x_mm * 0.8 + y_mm * 0.6 - 20
        inside = _sigmoid((dist + 10) / 7.0) * _sigmoid((70 - dist) / 7.0)
        light = 1.0 - 0.62 * inside
    else:
        raise ValueError(f"unknown lighting {name!r}")
    full = cv2.resize(
        light.astype(np.float32), (g.FRAME_W, g.FRAME_H), interpolation=cv2.INTER_LINEAR
    )
    return full, gain, flare


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return np.asarray(1 / (1 + np.exp(-np.clip(x, -50, 50))))
