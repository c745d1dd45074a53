"""python -m benchmarks [--quick] [--json FILE]
[--only skin,load,frame,threads,gltf,scene,bvh,clip,motion,posing,scale,gui,weights]"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

import pyskin

from . import cases as cases_mod
from . import peak, skinning
from .baselines import have_igl

TARGETS = []  # (name, passed, detail)


def target(name: str, passed: bool, detail: str) -> None:
    TARGETS.append((name, passed, detail))


def cpu_model() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return cpu


def machine() -> str:
    return (f"{os.cpu_count()} cores, {cpu_model()}, kernels {pyskin.kernel_build()}, "
            f"Python {platform.python_version()}, numpy {np.__version__}")


def table(rows, columns, fmt="{:>10}") -> None:
    print("  " + " ".join(fmt.format(c) for c in columns))
    for row in rows:
        cells = []
        for c in columns:
            v = row.get(c, "")
            cells.append(fmt.format(f"{v:.1f}" if isinstance(v, float) else v))
        print("  " + " ".join(cells))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer batch sizes, for a smoke run")
    ap.add_argument("--json", type=Path, help="also write every figure to this JSON file")
    ap.add_argument("--only", default="skin,load,frame,threads,gltf,scene,bvh,clip,motion,posing,scale,gui,weights",
                    help="comma-separated parts to run")
    ap.add_argument("--threads", type=int, default=2, help="threads for the batch figures (default 2)")
    args = ap.parse_args(argv)
    parts = set(args.only.split(","))
    rng = np.random.default_rng(0)
    results = {"machine": machine(), "cases": {}}
    print(f"pyskin {pyskin.__version__} benchmarks on {results['machine']}")
    sizes = (1, 16, 256) if args.quick else skinning.BATCH_SIZES

    with cases_mod.temp_dir() as tmp:
        tmp = Path(tmp)
        model1_stem, model1_desc = cases_mod.model1_stem(tmp)
        for desc, stem in cases_mod.cases(tmp):
            is_model1 = stem == model1_stem
            print(f"\n== {desc}")
            model = pyskin.load_model(stem)
            print(f"   {model.num_vertices} vertices, {model.num_faces} triangles, {model.num_joints} joints, "
                  f"max {model.max_influences} influences")
            res = results["cases"][desc] = {}
            if "load" in parts:
                f = skinning.load_figures(stem)
                res.update(f)
                print(f"   load: {f['load_ms']:.1f} ms for {f['bytes'] / 1e6:.2f} MB "
                      f"(reference {f['load_reference_ms']:.0f} ms, {f['load_speedup']:.0f}x)")
                if is_model1:
                    target("load a Model1-sized model <= 25 ms", f["load_ms"] <= 25, f"{f['load_ms']:.1f} ms")
            if "skin" in parts:
                f = skinning.one_pose_figures(model, rng)
                res.update(f)
                print(f"   one pose (set_pose + skin, Python call included): LBS {f['one_pose_lbs_ms']:.3f} ms, "
                      f"DQS {f['one_pose_dqs_ms']:.3f} ms; numpy dense {f['one_pose_numpy_ms']:.3f} ms "
                      f"-> {f['one_pose_speedup']:.1f}x"
                      + (f"; libigl M @ T {f['one_pose_igl_ms']:.3f} ms" if "one_pose_igl_ms" in f else ""))
                if is_model1:
                    target("one pose <= 0.15 ms and >= 15x numpy",
                           f["one_pose_lbs_ms"] <= 0.15 and f["one_pose_speedup"] >= 15,
                           f"{f['one_pose_lbs_ms']:.3f} ms, {f['one_pose_speedup']:.1f}x")
                rows = skinning.batch_figures(model, rng, args.threads, sizes)
                res["batch"] = rows
                t = args.threads
                print("   batch throughput, Mvert/s (t = threads; numpy = dense baseline):")
                igl_col = ["libigl"] if rows and "libigl" in rows[0] else []
                table(rows, ["N", "lbs_t1", f"lbs_t{t}", "dqs_t1", f"dqs_t{t}", "numpy"] + igl_col)
                for row in rows:
                    row["lbs_vs_numpy"] = row[f"lbs_t{t}"] / row["numpy"]
                print("   LBS vs numpy: " + ", ".join(f"N={r['N']}: {r['lbs_vs_numpy']:.0f}x" for r in rows))
                if igl_col:
                    print("   LBS vs libigl lbs_matrix: "
                          + ", ".join(f"N={r['N']}: {r[f'lbs_t{t}'] / r['libigl']:.1f}x" for r in rows))
                build = pyskin.kernel_build()
                bound = peak.lbs_bound(model, t)
                wide = peak.lbs_bound(model, t, peak.build_lanes(build)) if peak.build_lanes(build) > 8 else None
                res["kernel_build"] = build
                if bound and rows:
                    res["lbs_bound_mvert"] = bound
                    print(f"   hardware bound for LBS ({peak.mean_influences(model):.2f} influences per vertex; 12 "
                          f"multiply-adds per influence and 12 to apply, per vertex-pose) on {t} threads of "
                          f"this {cpu_model()}: {bound:.0f} Mvert/s from the measured 8-wide FMA peak"
                          + (f", {wide:.0f} from the 16-wide one" if wide else ""))
                    print(f"   kernels: the {build} build"
                          + (" (batches: 16 poses a register)" if build == "avx512" else ""))
                    if wide and wide < 1.5 * bound:
                        print("   note: this CPU's 512-bit multiply-adds are not much faster than its 256-bit ones "
                              f"({wide / bound:.2f}x); compare PYSKIN_SIMD=avx2 python -m benchmarks --only skin")
                    for r in rows:
                        r["lbs_share_of_bound"] = r[f"lbs_t{t}"] / bound
                        r["dqs_vs_lbs"] = r[f"dqs_t{t}"] / r[f"lbs_t{t}"]
                        if wide:
                            r["lbs_share_of_wide_bound"] = r[f"lbs_t{t}"] / wide
                            res["lbs_wide_bound_mvert"] = wide
                    print("   LBS share of the 8-wide bound: " + ", ".join(
                        f"N={r['N']}: {r['lbs_share_of_bound']:.0%}"
                        + (f" ({r['lbs_share_of_wide_bound']:.0%} of the 16-wide)" if wide else "") for r in rows))
                    print("   DQS / LBS: " + ", ".join(f"N={r['N']}: {r['dqs_vs_lbs']:.0%}" for r in rows))
                big = [r for r in rows if r["N"] in (256, 1024)]
                if is_model1 and big:
                    r = [r for r in big if r["N"] == 256][0]
                    target(f"batch LBS N=256 {t} threads >= 250 Mvert/s and >= 50x numpy",
                           r[f"lbs_t{t}"] >= 250 and r["lbs_vs_numpy"] >= 50,
                           f"{r[f'lbs_t{t}']:.0f} Mvert/s, {r['lbs_vs_numpy']:.0f}x")
                    if bound:
                        worst = min(b["lbs_share_of_bound"] for b in big)
                        target(f"batch LBS N=256 and 1024, {t} threads, >= 50% of the 8-wide FMA bound "
                               f"({bound:.0f} Mvert/s)", worst >= 0.5,
                               ", ".join(f"N={b['N']}: {b[f'lbs_t{t}']:.0f} Mvert/s = {b['lbs_share_of_bound']:.0%}"
                                         for b in big))
                    ratio = min(b[f"dqs_t{t}"] / b[f"lbs_t{t}"] for b in big)
                    target("DQS throughput >= 60% of LBS (N=256 and 1024)", ratio >= 0.6, f"{ratio:.0%}")
                if is_model1:
                    ms = res["one_pose_lbs_ms"]
                    floor = peak.one_pose_floor_ms(model, peak.build_lanes(build))
                    floor8 = peak.one_pose_floor_ms(model, 8)
                    note = ""
                    if floor is not None and floor8 is not None:
                        res["one_pose_floor_ms"] = floor
                        lanes = peak.build_lanes(build)
                        note = (f" (one core's multiply-add floor: {floor:.3f} ms with this build's {lanes}-wide "
                                "ones" + (f", {floor8:.3f} 8-wide" if lanes != 8 else "")
                                + ("; the target is below it: unreachable on one core" if floor > 0.03 else "") + ")")
                    target("one pose (set_pose + skin, Python call included) <= 0.03 ms", ms <= 0.03,
                           f"{ms:.3f} ms{note}")
                f = skinning.reference_figure(stem, rng)
                res.update(f)
                print(f"   vs pyskin.reference (N={f['reference_N']}): {f['core_mvert']:.1f} vs "
                      f"{f['reference_mvert']:.2f} Mvert/s -> {f['reference_speedup']:.0f}x")
                if is_model1:
                    mem = skinning.memory_figure(stem)
                    res["memory"] = mem
                    print(f"   memory: a batch of 1024 adds {mem['extra_kib'] / 1024:.1f} MiB beyond its "
                          f"{mem['output_kib'] / 1024:.0f} MiB output")
                    target("batch memory = output + O(V + J)", mem["extra_kib"] < 16 * 1024,
                           f"+{mem['extra_kib'] / 1024:.1f} MiB")
            if "threads" in parts and is_model1:
                from .contention import crossover_figures, latency_figures
                rows = latency_figures(model, rng)
                res["contention"] = rows
                print("   latency beside other work (LBS; ms; default threads against 1 thread, same condition):")
                by = {(r["N"], r["threads"], r["condition"]): r for r in rows}
                for r in rows:
                    if r["threads"] != "default":
                        continue
                    one = by[(r["N"], 1, r["condition"])]
                    print(f"     N={r['N']:<3} {r['condition']:<14} median {r['median_ms']:.3f} (1 thread "
                          f"{one['median_ms']:.3f}), p99 {r['p99_ms']:.3f}; median {r['vs_idle']:.2f}x idle, "
                          f"p99 {r['p99_vs_idle']:.1f}x")
                for n in sorted({r["N"] for r in rows}):
                    worst = max(by[(n, "default", c)]["vs_idle"] for c in ("after numpy", "one core busy"))
                    target(f"N={n}: median after numpy and with a busy core <= 1.5x idle", worst <= 1.5,
                           f"worst {worst:.2f}x")
                    slower = max(by[(n, "default", c)]["median_ms"] / by[(n, 1, c)]["median_ms"]
                                 for c in ("idle", "after numpy", "one core busy"))
                    target(f"N={n}: default threads never slower than 1 thread (10% noise)", slower <= 1.1,
                           f"worst {slower:.2f}x of 1 thread")
                if stem == model1_stem:
                    cross = crossover_figures(Path(stem))
                    res["crossover"] = cross
                    print("   two threads against one with the pool's cut-off disabled (work: LBS influences,"
                          " DQS x3):")
                    table(cross, ["V", "N", "method", "work", "t1_us", "t2_us", "gain"])
                    pays = [r["work"] for r in cross if r["gain"] >= 1.2]
                    print(f"   two threads gain >= 1.2x from work {min(pays) if pays else 'never'} here; "
                          f"the built-in cut-off is 100000 (cpp/skinning.cpp)")
            if "gltf" in parts and is_model1:
                from .gltf import JOINTS, VERTICES, gltf_figures
                f = gltf_figures(tmp, model, args.threads)
                res.update(f)
                print(f"   glTF character ({VERTICES} vertices, {JOINTS} joints, {f['gltf_bytes'] / 1e6:.1f} MB .glb "
                      f"written by save_gltf): load {f['gltf_load_ms']:.1f} ms; clip.sample {f['gltf_sample_ms']:.2f} ms, "
                      f"sample + skin one frame {f['gltf_frame_ms']:.2f} ms; batch of 256 local-transform poses "
                      f"{f['gltf_batch_mvert']:.0f} Mvert/s = {f['gltf_influence_rate']:.0f} M influences/s")
                print(f"   M influences/s, interleaved rounds: Model1 Euler {f['course_influence_rate']:.0f}, the same "
                      f"Model1 through save_gltf/load_model posed by local transforms {f['course_gltf_influence_rate']:.0f}, "
                      f"Model1 cut to 4 influences ({f['course_four_influences']:.2f} on average) (the character's count) "
                      f"{f['course_four_influence_rate']:.0f}")
                target("load a 2 MB, 28k-vertex, 65-joint .glb <= 40 ms", f["gltf_load_ms"] <= 40,
                       f"{f['gltf_load_ms']:.1f} ms")
                target("clip.sample + skin of one frame of it <= 0.5 ms", f["gltf_frame_ms"] <= 0.5,
                       f"{f['gltf_frame_ms']:.2f} ms")
                ratio = f["course_gltf_influence_rate"] / f["course_influence_rate"]
                target("glTF batch skinning at the course path's rate per influence, same rig (within 20%)",
                       ratio >= 0.8, f"{ratio:.0%}")
                ratio = f["gltf_influence_rate"] / f["course_four_influence_rate"]
                target("the 65-joint character at the rate of a course model with its influence count (within 20%)",
                       ratio >= 0.8, f"{ratio:.0%}")
            if "scene" in parts and is_model1:
                from .scene import scene_figures
                f = scene_figures(tmp, model, args.threads)
                res.update(f)
                print(f"   glTF scene ({f['scene_vertices']:.0f} vertices in {f['scene_parts']:.0f} parts of 3 skins, "
                      f"nodes and a static mesh, {f['scene_joints']:.0f} joints, {f['scene_columns']:.0f} weight "
                      f"columns, {f['scene_influences']:.2f} influences per vertex; {f['scene_targets']:.0f} morph "
                      f"targets of {f['scene_target_entries']:.0f} deltas, animated): M influences/s against Model1's "
                      f"course path ({f['course_influences']:.2f} per vertex), interleaved rounds:")
                print(f"   batch of 256 (local transforms, morph weights per pose) {f['scene_batch_rate']:.0f} "
                      f"({f['scene_batch_rate_no_morph']:.0f} with the weights at zero), "
                      f"course {f['course_batch_rate']:.0f}; one pose {f['scene_one_pose_ms']:.3f} ms = "
                      f"{f['scene_one_pose_rate']:.0f} (weights at zero {f['scene_one_pose_no_morph_ms']:.3f} ms), "
                      f"course {f['course_one_pose_rate']:.0f}; clip frame (sample, sample_morph_weights, skin) "
                      f"{f['scene_frame_ms']:.3f} ms = {f['scene_frame_rate']:.0f}")
                ratio = f["scene_batch_rate"] / f["course_batch_rate"]
                zero = f["scene_batch_rate_no_morph"] / f["course_batch_rate"]
                target("multi-part scene with morphs, batch of 256 at the course path's rate per influence "
                       "(within 20%)", ratio >= 0.8, f"{ratio:.0%} ({zero:.0%} with the morph weights at zero)")
                ratio = f["scene_one_pose_rate"] / f["course_one_pose_rate"]
                target("multi-part scene with morphs, one pose at the course path's rate per influence (within 20%)",
                       ratio >= 0.8, f"{ratio:.0%}")
            if "frame" in parts:
                from .frame import frame_figures
                f = frame_figures(model, rng)
                res.update(f)
                print(f"   offscreen frame 800x600: {f['frame_ms']:.2f} ms (skin + normals {f['frame_skin_ms']:.2f}, "
                      f"raster {f['frame_raster_ms']:.2f}; textured raster {f['frame_raster_textured_ms']:.2f}, "
                      f"1024x1024 RGBA, {f['frame_raster_textured_ms'] / f['frame_raster_ms']:.2f}x) "
                      f"for {f['frame_triangles']} triangles")
                if is_model1:
                    from .raster import raster_figures
                    g = raster_figures(model)
                    res.update(g)
                    print(f"   {g['raster_big_triangles']} triangles (40 copies) at 800x600: {g['raster_big_ms']:.1f} ms "
                          f"on 2 threads, {g['raster_big_1t_ms']:.1f} on 1 ({g['raster_big_speedup']:.2f}x, same "
                          f"picture: {bool(g['raster_big_identical'])}); numpy face normals of them "
                          f"{g['numpy_normals_ms']:.1f} ms: {g['raster_big_ratio']:.2f}x")
                    target("1.07M-triangle scene at 800x600 within half of numpy's face normals", g["raster_big_ratio"]
                           <= 0.5, f"{g['raster_big_ratio']:.2f}x ({g['raster_big_ms']:.0f} vs {g['numpy_normals_ms']:.0f} ms)")
                    target("offscreen frame <= 6 ms", f["frame_ms"] <= 6, f"{f['frame_ms']:.2f} ms")
                    target("textured raster of an 800x600 frame <= 8 ms", f["frame_raster_textured_ms"] <= 8,
                           f"{f['frame_raster_textured_ms']:.2f} ms")

        if "bvh" in parts:
            from .bvh import FRAMES, JOINTS, bvh_figures
            f = bvh_figures(tmp)
            results["bvh"] = f
            print(f"\n== BVH motion capture: a CMU-sized file ({JOINTS} joints with channels, {FRAMES} frames, "
                  f"{f['bvh_bytes'] / 1e6:.1f} MB)")
            rate = f["bvh_bytes"] / 1e6 / f["bvh_load_ms"] * 1e3
            print(f"   load_model {f['bvh_load_ms']:.1f} ms ({rate:.0f} MB/s); "
                  f"Python's float() over the same numbers alone {f['bvh_python_floats_ms']:.1f} ms "
                  f"({f['bvh_python_floats_ms'] / f['bvh_load_ms']:.2f}x the whole load); "
                  f"clip.sample {f['bvh_sample_ms']:.2f} ms"
                  + (f"; the shared Mixamo walk {f['mixamo_load_ms']:.1f} ms" if "mixamo_load_ms" in f else ""))
            target("load a 3 MB CMU-sized BVH <= 150 ms", f["bvh_load_ms"] <= 150, f"{f['bvh_load_ms']:.1f} ms")

        if "clip" in parts:
            from .clip_sampling import sampling_figures
            f = sampling_figures()
            results["clip"] = f
            print("\n== clip sampling: Clip.sample per frame against one set_local_transforms + skin of the same "
                  "model (measured in the same rounds)")
            for case in ("fox", "walk"):
                c = {k[len(f"clip_{case}_"):]: v for k, v in f.items() if k.startswith(f"clip_{case}_")}
                if c:
                    print(f"   {case} ({c['tracks']:.0f} tracks, {c['vertices']:.0f} vertices): Clip.sample "
                          f"{c['sample_us']:.0f} us, baseline {c['frame_us']:.0f} us -> {c['sample_per_frame']:.2f}x; "
                          f"sample_many {c['sample_many_us_per_frame']:.1f} us a frame")

        if "motion" in parts:
            from .motion import bake_figures, export_figures
            f = {**bake_figures(model1_stem, args.threads), **export_figures(tmp)}
            results["motion"] = f
            print(f"\n== motion: bake {f['bake_frames']} frames of {model1_desc}, video of {f['export_frames']} "
                  f"humanoid frames at 640x480")
            print(f"   bake {f['bake_ms']:.0f} ms ({f['bake_mvert']:.0f} Mvert/s) against skin_batch of the same "
                  f"local transforms {f['bake_skin_batch_ms']:.0f} ms -> {f['bake_ratio']:.0%} of its throughput; "
                  f"clip.sample_many {f['bake_sample_many_ms']:.1f} ms (clip.sample in a loop "
                  f"{f['bake_sample_loop_ms']:.0f} ms)")
            print(f"   export, frames/s with encoding: MP4 {f['export_mp4_fps']:.0f}, GIF {f['export_gif_fps']:.0f}, "
                  f"PNG sequence {f['export_png_fps']:.0f}; drawing alone {f['export_render_only_fps']:.0f}")
            target("bake 1,000 frames of Model1 at skin_batch's throughput (within 10%)", f["bake_ratio"] >= 0.9,
                   f"{f['bake_ratio']:.0%}")
            target("export 300 frames at 640x480 to MP4 >= 60 frames/s", f["export_mp4_fps"] >= 60,
                   f"{f['export_mp4_fps']:.0f} frames/s")

        if "scale" in parts:
            try:
                from .scale import scale_figures
                f = scale_figures(model1_stem, args.threads, quick=args.quick)
            except ImportError as e:  # the dask extra is not installed
                print(f"\n== scale (Dask): skipped ({e})")
            else:
                results["scale"] = f
                print(f"\n== scale: pyskin.dask.skin of N = {f['N']} poses of {model1_desc}, chunks of 256")
                print(f"   in-process skin_batch on {f['workers']} threads {f['in_process_mvert']:.0f} Mvert/s "
                      f"(into a reused out= {f['in_process_out_mvert']:.0f}); "
                      f"dask threads {f['threads_mvert']:.0f} ({f['threads_mvert'] / f['in_process_mvert']:.0%}); "
                      f"LocalCluster of {f['workers']} 1-thread worker processes {f['cluster_mvert']:.0f} "
                      f"({f['cluster_vs_in_process']:.0%}, results left on the workers; gathered to the client "
                      f"{f['gathered_mvert']:.0f})")
                print(f"   scheduler cost: {f['overhead_ms_per_chunk']:.2f} ms per chunk beyond in-process skinning; "
                      f"a no-op task {f['noop_task_ms']:.2f} ms")
                table(f["by_chunk"], ["chunk", "chunks", "mvert", "vs_in_process", "overhead_ms_per_chunk"], "{:>12}")
                print(f"   streamed to Zarr: {f['memory_poses']} poses ({f['memory_output_gib']:.2f} GiB) in "
                      f"{f['memory_seconds']:.1f} s ({f['memory_mvert']:.0f} Mvert/s with the writes), peak "
                      f"{f['memory_peak_mib']:.1f} MiB above the start = {f['memory_peak_chunks']:.2f} chunks of "
                      f"{f['memory_chunk_mib']:.1f} MiB (model {f['memory_model_mib']:.1f} MiB)")
                target("Dask LocalCluster, 2 workers, N = 4096: >= 80% of in-process skin_batch",
                       f["cluster_vs_in_process"] >= 0.8, f"{f['cluster_vs_in_process']:.0%}")
                target("streamed batch peak < 2 chunks of output + the model",
                       f["memory_peak_mib"] < 2 * f["memory_chunk_mib"] + f["memory_model_mib"],
                       f"{f['memory_peak_mib']:.1f} MiB, {f['memory_peak_chunks']:.2f} chunks")

        if "posing" in parts:
            from .posing import posing_figures
            f = posing_figures()
            results["posing"] = f
            print(f"\n== posing: the bundled humanoid ({f['posing_joints']:.0f} joints, "
                  f"{f['posing_vertices']:.0f} vertices)")
            print(f"   IK: one damped least squares step {f['ik_step_ms']:.3f} ms (a solve of one step with its set-up "
                  f"{f['ik_solve_1_ms']:.3f} ms; forward kinematics alone {f['ik_forward_ms']:.3f} ms, one a step and one per halving)")
            print(f"   distortion of one pose {f['distortion_ms']:.1f} ms ({f['distortion_ms'] / f['distortion_skin_ms']:.0f}x "
                  f"the LBS skin it measures, {f['distortion_skin_ms']:.2f} ms)")
            target("one IK step for an 18-joint figure <= 1 ms", f["ik_step_ms"] <= 1.0, f"{f['ik_step_ms']:.3f} ms")

        if "weights" in parts:
            from .weights import weights_figures
            f = weights_figures(args.threads, rng)
            results["weights"] = f
            print("\n== automatic weights (bone heat) against the course's .attach; RMS of 20 random poses / extent")
            for name in ("Model1", "Model2"):
                if name in f:
                    r = f[name]
                    print(f"   {name}: same dominant joint {r['dominant']:.1%}, mean L1 {r['l1']:.3f}, RMS posed "
                          f"{r['rms']:.2%}; {r['seconds']:.2f} s (visibility {r['visibility_s']:.2f}, Laplacian "
                          f"{r['laplacian_s']:.2f}, solve {r['solve_s']:.2f}, {r['solver']}); {r['unseen']} vertices "
                          f"see no bone, {r['fallback']} fall back")
                    print(f"   {name} with Pinocchio's nearest-bone rule (nearest=\"any\"): same dominant joint "
                          f"{r['any_dominant']:.1%}, mean L1 {r['any_l1']:.3f}, RMS posed {r['any_rms']:.2%}; "
                          f"{r['any_seconds']:.2f} s")
                    if "blender_dominant" in r:
                        print(f"   {name} Blender 3.4 Automatic Weights (same segments): same dominant joint "
                              f"{r['blender_dominant']:.1%}, mean L1 {r['blender_l1']:.3f}, RMS posed "
                              f"{r['blender_rms']:.2%}; {r['blender_seconds']:.2f} s (its parenting alone)")
                        target(f"{name}: pyskin at least as close to the course as Blender (dominant, L1, RMS)",
                               r["dominant"] >= r["blender_dominant"] and r["l1"] <= r["blender_l1"]
                               and r["rms"] <= r["blender_rms"],
                               f"{r['dominant']:.1%}/{r['l1']:.3f}/{r['rms']:.2%} vs Blender "
                               f"{r['blender_dominant']:.1%}/{r['blender_l1']:.3f}/{r['blender_rms']:.2%}")
                    target(f"{name}: >= 90% same dominant joint as the course", r["dominant"] >= 0.9,
                           f"{r['dominant']:.1%}")
                    target(f"{name}: RMS posed distance <= 1% of the size", r["rms"] <= 0.01, f"{r['rms']:.2%}")
            if "Model1" in f:
                target("Model1 auto weights <= 2 s including visibility", f["Model1"]["seconds"] <= 2,
                       f"{f['Model1']['seconds']:.2f} s")
            big = f["big"]
            print(f"   {big['vertices']} vertices ({big['source']} subdivided): {big['seconds']:.2f} s (visibility "
                  f"{big['visibility_s']:.2f}, Laplacian {big['laplacian_s']:.2f}, solve {big['solve_s']:.2f})")
            if "blender_seconds" in big:
                print(f"   Blender's Automatic Weights on it: {big['blender_seconds']:.2f} s")
            target("50k-vertex auto weights <= 10 s", big["seconds"] <= 10, f"{big['seconds']:.2f} s")

        if "skin" in parts:
            stems = {1: model1_stem, 2: cases_mod.write_model1_like(tmp, scale=2),
                     4: cases_mod.write_model1_like(tmp, scale=4)}
            rows = skinning.scaling_figures(stems, rng)
            results["scaling"] = rows
            print("\n== scaling (LBS, ns per vertex-pose; flat = linear in N and V)")
            table(rows, ["V", "N", "ns_per_vertex_pose"], "{:>20}")
            per = [r["ns_per_vertex_pose"] for r in rows]
            spread = max(per) / min(per)
            target("linear in N and V (ns per vertex-pose within 1.5x)", spread <= 1.5, f"spread {spread:.2f}x")

    if "gui" in parts:
        try:
            from .gui import gui_figures
        except ImportError as e:
            print(f"\n== GUI frame: skipped ({e})")
        else:
            f = gui_figures()
            results["gui"] = f
            if f:
                target("GUI >= 40 fps with pyskin's part <= 25%", f["fps"] >= 40 and f["pyskin_share"] <= 0.25,
                       f"{f['fps']:.0f} fps, pyskin {f['pyskin_share']:.0%}")
                play = f.get("play")
                if play:
                    target("playback of the humanoid at 800x600 >= 30 fps, no frame > 50 ms",
                           play["fps"] >= 30 and play["max_ms"] <= 50,
                           f"{play['fps']:.0f} fps, longest frame {play['max_ms']:.0f} ms")

    if not have_igl():
        print("\nlibigl: not installed, not compared (pip install libigl, or the [bench] extra)")
    print("\n== targets")
    for name, passed, detail in TARGETS:
        print(f"  {'PASS' if passed else 'MISS'}  {name}: {detail}")
    results["targets"] = [{"name": n, "pass": p, "detail": d} for n, p, d in TARGETS]
    if args.json:
        args.json.write_text(json.dumps(results, indent=2, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
