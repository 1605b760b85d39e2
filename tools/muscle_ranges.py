#!/usr/bin/python3
"""Do the fetus's muscles keep their action over each joint's range? For every right-side joint
coordinate of models/fetus/body.toml with a range (pin and universal `ranges_deg`, a ball's
`euler_xyz_deg`, or its swing-twist bounds about each axis), the moment arms of every muscle in the initial posture and with that one
coordinate moved to each end of its range (the rest of the body as it starts), from `fetalsim
info` on a model that extends MODEL (default models/fetus/alive_tpd.toml) with the segment's
`initial` overridden. A muscle whose arm about the coordinate's speed is at least 0.2 mm in
the initial posture "keeps" its action at an end if the arm there has the same sign and is at
least 0.05 mm; otherwise it flips (or is lost). A ball's Euler angle is compared about the speed
of the same axis of its parent-side frame. Some flips are anatomy (the hip adductors flex the
extended hip and extend the flexed one); others are straight paths that need a via point or a
wrapping surface.

usage: /usr/bin/python3 tools/muscle_ranges.py [MODEL] [--fetalsim build/fetalsim] [--out docs/muscle_table/ranges.md]
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def arms(fetalsim, model, overrides, tmp):
    """Moment arms (mm) per muscle and speed from `fetalsim info`, with segments' `initial` overridden."""
    m = os.path.join(tmp, 'model.toml')
    with open(m, 'w') as f:
        f.write('extends = "%s"\n' % model)
        for seg, key, val in overrides:
            f.write('[[segment]]\nname = "%s"\ninitial = { %s = [%s] }\n' % (seg, key, ', '.join('%.6g' % v for v in val)))
    s = os.path.join(tmp, 'scenario.toml')
    with open(s, 'w') as f:
        f.write('[model]\nfile = "%s"\n' % m)
    r = subprocess.run([fetalsim, 'info', s], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit('muscle_ranges.py: fetalsim info failed: ' + r.stderr.strip()[-400:])
    res, name = {}, None
    for line in r.stdout.split('\n'):
        mm = re.match(r'\s+muscle (\S+)\s', line)
        if mm:
            name = mm.group(1)
            continue
        mm = re.match(r'\s+moment arms:(.*)$', line)
        if mm and name:
            t = mm.group(1).split()
            res[name] = {t[i]: float(t[i + 1]) for i in range(0, len(t) - 1, 2)} if t != ['none'] else {}
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('model', nargs='?', default=os.path.join(ROOT, 'models', 'fetus', 'alive_tpd.toml'))
    ap.add_argument('--fetalsim', default=os.path.join(ROOT, 'build', 'fetalsim'))
    ap.add_argument('--out', default=os.path.join(ROOT, 'docs', 'muscle_table', 'ranges.md'))
    a = ap.parse_args()
    with open(os.path.join(ROOT, 'models', 'fetus', 'body.toml'), 'rb') as f:
        body = tomllib.load(f)
    tmp = tempfile.mkdtemp(prefix='muscle_ranges_')
    base = arms(a.fetalsim, os.path.abspath(a.model), [], tmp)
    rows, kept_all, total_all = [], 0, 0
    for seg in body['segment']:
        name = seg['name']
        if not name.endswith('_right') and name not in ('neck', 'head', 'chest', 'hip'):
            continue
        lim, init = seg.get('limits', {}), seg.get('initial', {})
        if 'ranges_deg' in lim:
            key, start = 'angles_deg', list(init.get('angles_deg', [0.0] * len(lim['ranges_deg'])))
            speeds = ['rate'] if seg['joint'] == 'pin' else ['rate_x', 'rate_y']
            ranges = lim['ranges_deg']
        elif 'euler_xyz_deg' in lim:
            key, start = 'euler_xyz_deg', list(init.get('euler_xyz_deg', [0.0, 0.0, 0.0]))
            speeds, ranges = ['wx', 'wy', 'wz'], lim['euler_xyz_deg']
        elif isinstance(lim.get('swing_deg'), dict):
            # A swing-twist limit: the swing's bounds about the two other axes and the twist's
            # about the twist axis, each end reached by that one Euler angle.
            key, start = 'euler_xyz_deg', list(init.get('euler_xyz_deg', [0.0, 0.0, 0.0]))
            axis = lim.get('twist_axis', 'z')
            speeds = ['wx', 'wy', 'wz']
            ranges = [lim.get('twist_deg', [-180, 180]) if c == axis else lim['swing_deg'][c] for c in 'xyz']
        else:
            continue
        for k, (lo, hi) in enumerate(ranges):
            speed = name + '.' + speeds[k]
            for end in (lo, hi):
                val = list(start)
                val[k] = end
                got = arms(a.fetalsim, os.path.abspath(a.model), [(name, key, val)], tmp)
                n, flips = 0, []
                for mus, d in base.items():
                    if mus.endswith('_left') or abs(d.get(speed, 0.0)) < 0.2:
                        continue
                    n += 1
                    b = got.get(mus, {}).get(speed, 0.0)
                    if b * d[speed] < 0 or abs(b) < 0.05:
                        flips.append('%s %+.2f → %+.2f' % (mus[:-6] if mus.endswith('_right') else mus, d[speed], b))
                total_all += n
                kept_all += n - len(flips)
                rows.append((speed, '%s %g°' % (key.split('_')[0], end), n, flips))
    with open(a.out, 'w') as f:
        f.write('# Muscle actions over the joints\' ranges\n\n')
        f.write('Written by `/usr/bin/python3 tools/muscle_ranges.py` (its docstring gives the rule) on `%s`. Per '
                'right-side coordinate and range end: the muscles with an arm of at least 0.2 mm about its speed in '
                'the initial posture, and those whose arm flips sign or falls below 0.05 mm with that coordinate at '
                'the end (mm, initial → end).\n\n' % os.path.relpath(a.model, ROOT))
        f.write('Kept: %d of %d (muscle, coordinate, end) triples.\n\n' % (kept_all, total_all))
        f.write('| speed | end | muscles | flipped or lost |\n|---|---|---|---|\n')
        for speed, end, n, flips in rows:
            f.write('| %s | %s | %d | %s |\n' % (speed, end, n, '; '.join(flips) if flips else '—'))
    print('wrote %s: kept %d of %d' % (a.out, kept_all, total_all))


if __name__ == '__main__':
    main()
