#!/bin/bash
cd /work/main; . .venv/bin/activate
cmd="$1"; h=$(echo "$cmd" | md5sum | cut -c1-8)
$cmd --json --quiet > /tmp/static/$h.json 2>/tmp/static/$h.err
python3 -c "
import json,sys; d=json.load(open('/tmp/static/$h.json')); print(json.dumps({'command': sys.argv[1], 'outcome': d['outcome'], 'strike_with': d.get('strike_with'), 'strike_time_s': d.get('strike_time_s'), 'failure_in_exposure': d.get('failure_in_exposure'), 'transition_hold': d.get('transition_hold'), 'transition_min_clearance_m': d.get('transition_min_clearance_m'), 'predicted_clearance_m': d.get('predicted_clearance_m')}))" "$cmd" >> /tmp/static/results.jsonl
