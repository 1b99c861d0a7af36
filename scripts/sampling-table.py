#!/usr/bin/env python3
"""The table of docs/model.md ("Sampling") from `natlab evaluate` outputs (eval-NAME.json):
the Orig (test) column from the first file, one column per file for its samples.
    scripts/sampling-table.py out/sampling/eval-prior.json out/sampling/eval-mixture-full.json ..."""
import json,sys
rows=[("standing share","standing_share"),("backwards share of moving","backwards_share_of_moving"),("gesture root speed m/s (median)","gesture_root_speed_m_per_s"),("walking speed m/s (median)","walking_speed_m_per_s"),("walking periodicity (median)","walking_periodicity"),("k-NN precision","precision"),("k-NN recall","recall"),("k-NN recall at test size","recall_at_test_size"),("classes covered","classes_covered")]
files=sys.argv[1:]
evs=[(f.split('/')[-1][5:-5], json.load(open(f))['samples']) for f in files]
hdr="| figure | Orig (test) | " + " | ".join(n for n,_ in evs) + " |"
print(hdr); print("|"+"---|"*(len(evs)+2))
def fmt(v):
    if v is None: return "—"
    if isinstance(v,float): return f"{v:.2f}" if abs(v)>=0.1 or v==0 else f"{v:.3f}"
    return str(v)
for name,key in rows:
    o=evs[0][1]['orig'].get(key)
    print(f"| {name} | {fmt(o)} | " + " | ".join(fmt(s['gen'].get(key)) for _,s in evs)+" |")
o=evs[0][1]['orig']['nearest_clip_mm']
print(f"| nearest training clip, mm: min / median | {o['min']:.1f} / {o['median']:.1f} | " + " | ".join(f"{s['gen']['nearest_clip_mm']['min']:.1f} / {s['gen']['nearest_clip_mm']['median']:.1f}" for _,s in evs)+" |")
print(f"| clips within 20 mm of a training clip | {o['within_20_mm']} of {evs[0][1]['orig']['clips']} | " + " | ".join(f"{s['gen']['nearest_clip_mm']['within_20_mm']} of {s['gen']['clips']}" for _,s in evs)+" |")
print(f"| closer than the median Orig clip ({evs[0][1]['memorisation']['orig_median_nearest_mm']:.1f} mm) | | " + " | ".join(str(s['memorisation']['gen_closer_than_orig_median']) for _,s in evs)+" |")
print(f"| moving clips | {evs[0][1]['orig']['moving']} | " + " | ".join(str(s['gen']['moving']) for _,s in evs)+" |")
