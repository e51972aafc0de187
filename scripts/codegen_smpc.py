"""``python scripts/codegen_smpc.py [--settings TOML] [--out DIR]``: the SMPC step as C99.

Generates the C of :func:`smpc_autopilot.codegen.generate` for the (cached) design of the
settings: header, solver source, data and a JSON manifest in DIR; prints each loop's size.
Exit status: 0 written, 2 bad input (one line on stderr).
"""

from __future__ import annotations

from campaigns.cli import OneLineParser, fail
from campaigns.config import load_settings
from smpc_autopilot.codegen import CodegenSettings, generate


def main(argv=None) -> int:
    """Run the CLI; returns the exit status."""
    from smpc_autopilot.design import design_smpc
    from smpc_autopilot.settings import SettingsError, SMPCSettings

    p = OneLineParser(prog="codegen_smpc.py",
                      description="Generate the SMPC step as C99 for the autopilot chip.")
    p.add_argument("--settings", help="design settings TOML, an [smpc] table (default: the "
                   "defaults)")
    p.add_argument("--out", default="build/mh850_c", help="output folder")
    p.add_argument("--max-iterations", type=int, default=CodegenSettings.max_iterations)
    p.add_argument("--soft-iterations", type=int, default=CodegenSettings.soft_iterations)
    args = p.parse_args(argv)
    try:
        cs = CodegenSettings(max_iterations=args.max_iterations,
                             soft_iterations=args.soft_iterations)
        settings = (load_settings(args.settings, SMPCSettings, "smpc") if args.settings
                    else SMPCSettings())
    except (SettingsError, ValueError) as exc:
        fail(f"codegen_smpc.py: error: {exc}")
    design = design_smpc(settings)
    manifest = generate(design, args.out, cs)
    for name, info in manifest["loops"].items():
        print(f"{name}: {info['decisions']} decisions, {info['rows']} rows "
              f"({info['design_rows']} design rows)")
    print(f"wrote {', '.join(manifest['files'])} to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
