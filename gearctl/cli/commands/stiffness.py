"""``gearctl stiffness``: the mesh stiffness of a gear pair from its geometry."""

from gearctl.cli import text
from gearctl.cli.output import Output


def run(args):
    """Compute the mesh stiffness (ISO 6336-1 method B or PEM) and print its key numbers."""
    from gearctl.gears.geometry import GearPair
    from gearctl.gears.stiffness import mesh_stiffness
    from gearctl.progress import ProgressBar

    pair = GearPair(
        z1=args.z1,
        z2=args.z2,
        module=args.module,
        face_width=args.face_width,
        pressure_angle=args.pressure_angle,
        helix_angle=args.helix_angle,
        x1=args.x1,
        x2=args.x2,
    )
    bar = ProgressBar(f"stiffness {args.method}")
    try:
        res = mesh_stiffness(
            pair,
            args.method,
            E=args.E,
            nu=args.nu,
            harmonics=args.harmonics,
            torque=args.torque,
            bore_diameter=args.bore,
            progress=bar if bar.enabled and args.method == "pem" else None,
        )
    finally:
        bar.close()
    payload = res.to_dict()
    out = Output(args)
    if out:
        from gearctl import plots

        out.data("stiffness.json", res)
        out.figure(plots.mesh_stiffness_plot(res), "stiffness.png")
    out.emit(payload, text.stiffness(pair, res))
