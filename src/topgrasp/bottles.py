"""Procedural bottles: surfaces of revolution with a random body, shoulder and neck profile."""

import numpy as np
import trimesh


def bottle_mesh(rng: np.random.Generator, sections: int = 48) -> trimesh.Trimesh:
    """A closed, watertight bottle of height 1 (scaled into the group's range later).

    The profile (radius over height) is a cylinder-like body, a smooth cosine shoulder down to
    the neck radius, a straight neck and a slight lip; all proportions are drawn from `rng`."""
    body_radius = rng.uniform(0.09, 0.18)  # relative to height 1: 3-11 cm wide at 15-30 cm
    body_height = rng.uniform(0.45, 0.7)
    shoulder_height = rng.uniform(0.08, 0.2)
    neck_radius = rng.uniform(0.3, 0.55) * body_radius
    base_round = rng.uniform(0.1, 0.3) * body_radius
    bulge = rng.uniform(-0.08, 0.12)  # barrel (>0) or waist (<0) of the body

    z_body = np.linspace(base_round, body_height, 12)
    r_body = body_radius * (1 + bulge * np.sin(np.pi * (z_body - base_round) / body_height))
    z_shoulder = np.linspace(body_height, body_height + shoulder_height, 10)[1:]
    blend = 0.5 - 0.5 * np.cos(np.pi * (z_shoulder - body_height) / shoulder_height)
    r_shoulder = r_body[-1] + (neck_radius - r_body[-1]) * blend
    z_neck = np.linspace(body_height + shoulder_height, 0.97, 5)[1:]
    r_neck = np.full_like(z_neck, neck_radius)
    # Closed profile: from the axis at the bottom, out along a rounded base, up, back to the axis.
    profile = np.concatenate(
        [
            [[0.0, 0.0], [body_radius - base_round, 0.0]],
            np.stack([r_body, z_body], axis=1),
            np.stack([r_shoulder, z_shoulder], axis=1),
            np.stack([r_neck, z_neck], axis=1),
            [[neck_radius * 1.08, 0.985], [neck_radius * 1.08, 1.0], [0.0, 1.0]],
        ]
    )
    mesh = trimesh.creation.revolve(profile, sections=sections)
    trimesh.repair.fix_normals(mesh)
    return mesh
