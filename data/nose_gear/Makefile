# The example nose gear's pipeline as a make DAG: `make -C data/nose_gear -j2 map` reruns
# only stale stages and meshes parts in parallel. Outputs go to $(OUT).
#
#   reduce    the parts' mode sets (n_k = 0, the study's reduced model) and tables
#   check     the parts' tables against reference/ (rtol 1e-6) and the airborne modes
#             against the study's Table 7.1 (10 %)
#   airborne  Table 7.1: the gear in the air, n_k = 0 beside n_k = 10
#   branch    continuation in V at Fz = 20 kN: Hopf points, eigenvalue traces, static tire
#             yaw and lateral offset, the critical modes as ParaView animations
#   map       the stability map in (V, Fz): Hopf curves, slices in V at 11 loads and the
#             time simulations that verify it, in one figure (the main command's result)
#   check-map the map's Hopf points at 20 kN against the study's and the simulations'
#             agreement with the map
#   rake15    the rake-15 mm variant's map
#   simple-map  the simplified gear (models/simple_gear.toml) and its map
SHIMMY_BIN ?= ../../build/release/stages
PYTHON ?= /usr/bin/python3
OUT ?= out
PARTS := cylinder piston upper_link lower_link
ALL_PARTS := $(PARTS) piston_rake15
# The map's resolution: loads of the slices, and the simulation grid (V values x loads).
FZ_SLICES ?= 4000 6000 8000 10000 12000 14000 16000 18000 20000 22000 24000
SIM_V ?= 3 10 25 45 65 85
SIM_FZ ?= 4000 8000 12000 16000 20000
SIM_T ?= 1
# The curves get a point located exactly at each slice's load (to compare the slices with).
comma := ,
empty :=
space := $(empty) $(empty)
AT_SLICES = $(subst $(space),$(comma),$(strip $(FZ_SLICES)))
# The map's Hopf curves (shimmy-analyse hopf-curve, after --system): one home, which the
# benchmark reads too (make --eval) for its one-thread baseline.
MAP_CURVES = --set V=1 --parameter V --to 80 --second Fz --second-range 4000:24000 --at-second $(AT_SLICES)

ANALYSE := $(SHIMMY_BIN)/shimmy-analyse
# The gear in the air with the stroke locked at 5 in (model.toml's header says why).
AIRBORNE := --set Fz=0 --set runway=-1 --set k_hold=1e10 --set k_lock=1e9 --set k_steer=1

.PHONY: all mesh reduce check check-map clean airborne branch map rake15 simple-map
all: reduce
mesh: $(ALL_PARTS:%=$(OUT)/%.fe.h5)
reduce: $(ALL_PARTS:%=$(OUT)/%.modes.h5)

$(OUT) $(OUT)/nk10 $(OUT)/rake15:
	mkdir -p $@

$(OUT)/cylinder.fe.h5: parts/cylinder.toml geometry/cylinder.stl $(SHIMMY_BIN)/shimmy-mesh | $(OUT)
	$(SHIMMY_BIN)/shimmy-mesh $< -o $@
$(OUT)/piston.fe.h5: parts/piston.toml geometry/piston.stl $(SHIMMY_BIN)/shimmy-mesh | $(OUT)
	$(SHIMMY_BIN)/shimmy-mesh $< -o $@
$(OUT)/piston_rake15.fe.h5: parts/piston_rake15.toml geometry/piston_rake15.stl $(SHIMMY_BIN)/shimmy-mesh | $(OUT)
	$(SHIMMY_BIN)/shimmy-mesh $< -o $@
$(OUT)/upper_link.fe.h5: parts/upper_link.toml geometry/torque_link.stl $(SHIMMY_BIN)/shimmy-mesh | $(OUT)
	$(SHIMMY_BIN)/shimmy-mesh $< -o $@
$(OUT)/lower_link.fe.h5: parts/lower_link.toml geometry/torque_link.stl $(SHIMMY_BIN)/shimmy-mesh | $(OUT)
	$(SHIMMY_BIN)/shimmy-mesh $< -o $@

clean:
	rm -rf $(OUT)

# Craig-Bampton with n_k = 0 fixed-interface modes, as the study's reduced model; n_k = 10
# in $(OUT)/nk10 for the "unreduced" column of Table 7.1.
NK ?= 0
$(OUT)/%.modes.h5: $(OUT)/%.fe.h5 $(SHIMMY_BIN)/shimmy-reduce
	$(SHIMMY_BIN)/shimmy-reduce $< -o $@ --modes $(NK) --table $(OUT)/$*.frequencies.csv
$(OUT)/nk10/%.modes.h5: $(OUT)/%.fe.h5 $(SHIMMY_BIN)/shimmy-reduce | $(OUT)/nk10
	$(SHIMMY_BIN)/shimmy-reduce $< -o $@ --modes 10 --no-view

# The gear model next to its mode sets (model.toml names them relative to itself).
$(OUT)/model.h5: model.toml $(PARTS:%=$(OUT)/%.modes.h5) $(SHIMMY_BIN)/shimmy-assemble
	cp $< $(OUT)/model.toml
	$(SHIMMY_BIN)/shimmy-assemble $(OUT)/model.toml -o $@
$(OUT)/nk10/model.h5: model.toml $(PARTS:%=$(OUT)/nk10/%.modes.h5) $(SHIMMY_BIN)/shimmy-assemble
	cp $< $(OUT)/nk10/model.toml
	$(SHIMMY_BIN)/shimmy-assemble $(OUT)/nk10/model.toml -o $@ -q
# The rake-15 variant: the same model on the rake-15 piston (the equilibrium places it).
$(OUT)/rake15/model.h5: model.toml $(PARTS:%=$(OUT)/%.modes.h5) $(OUT)/piston_rake15.modes.h5 $(SHIMMY_BIN)/shimmy-assemble | $(OUT)/rake15
	sed -e 's|^modes = "piston.modes.h5"|modes = "piston_rake15.modes.h5"|' -e 's|^modes = "\(.*\)"|modes = "../\1"|' \
	  -e 's|^name = "example nose gear"|name = "example nose gear, rake 15 mm"|' $< > $(OUT)/rake15/model.toml
	$(SHIMMY_BIN)/shimmy-assemble $(OUT)/rake15/model.toml -o $@

# Table 7.1: the damped modes of the gear in the air, reduced beside unreduced.
$(OUT)/airborne/nk0/equilibrium.h5: $(OUT)/model.h5 $(ANALYSE)
	mkdir -p $(@D)
	$(ANALYSE) equilibrium --system $< $(AIRBORNE) -o $(@D) -q
$(OUT)/airborne/nk10/equilibrium.h5: $(OUT)/nk10/model.h5 $(ANALYSE)
	mkdir -p $(@D)
	$(ANALYSE) equilibrium --system $< $(AIRBORNE) -o $(@D) -q
$(OUT)/airborne_modes.csv: $(OUT)/airborne/nk0/equilibrium.h5 $(OUT)/airborne/nk10/equilibrium.h5 airborne_modes.py gear_common.py reference/airborne_modes.csv
	$(PYTHON) airborne_modes.py --reduced $(OUT)/airborne/nk0/equilibrium.h5 \
	  --unreduced $(OUT)/airborne/nk10/equilibrium.h5 -o $@ --check reference/airborne_modes.csv
airborne: $(OUT)/airborne_modes.csv

# Eigenfrequency tables against the committed references, and Table 7.1 (what CI checks).
# Every part is checked (a drift in one does not hide another); the check's own mode sets
# go to a scratch folder that is removed afterwards.
check: mesh $(OUT)/airborne_modes.csv
	@scratch=$$(mktemp -d) && trap 'rm -rf "$$scratch"' EXIT && failed="" && \
	for p in $(ALL_PARTS); do $(SHIMMY_BIN)/shimmy-reduce $(OUT)/$$p.fe.h5 -o $$scratch/$$p.modes.h5 --no-view -q \
	  --modes $(NK) --check reference/$$p.frequencies.csv --rtol 1e-6 && echo "check: $$p frequencies: ok" \
	  || failed="$$failed $$p"; done; \
	if [ -n "$$failed" ]; then echo "check: frequency tables drifted for:$$failed" >&2; exit 1; fi

# Continuation in V at Fz = 20 kN, d_damper = 0.03 (the model's defaults).
$(OUT)/branch/continue.h5: $(OUT)/model.h5 $(ANALYSE) gear_plots.py critical_mode.py gear_common.py
	mkdir -p $(@D)
	$(ANALYSE) continue --system $< --set V=1 --parameter V --to 80 -o $(@D) --plot
	$(PYTHON) gear_plots.py branch $@ $(OUT)/model.h5
	mkdir -p $(@D)/critical
	$(PYTHON) critical_mode.py $@ $(OUT)/model.h5 $(OUT) $(@D)/critical --frames 12
branch: $(OUT)/branch/continue.h5

# The stability map: the Hopf curves in (V, Fz), the slices in V and the simulations.
# $(1): output folder, $(2): model.h5.
define MAP_RULES
$(1)/hopf-curve.h5: $(2) $$(ANALYSE)
	mkdir -p $$(@D)
	$$(ANALYSE) hopf-curve --system $$< $$(MAP_CURVES) -o $$(@D) -q
$(1)/slices.csv: $(2) $$(ANALYSE) gear_plots.py gear_common.py
	mkdir -p $$(@D)/slices
	for fz in $$(FZ_SLICES); do mkdir -p $$(@D)/slices/Fz$$$$fz && \
	  $$(ANALYSE) continue --system $$< --set V=1 --set Fz=$$$$fz --parameter V --to 80 \
	  -o $$(@D)/slices/Fz$$$$fz -q || exit 1; done
	$$(PYTHON) gear_plots.py slices $$(@D)/slices $$@
$(1)/simulations/V%/simulate.h5: $(2) $$(ANALYSE)
	mkdir -p $$(@D)
	x=$$*; $$(ANALYSE) simulate --system $$< --set V=$$$${x%%_Fz*} --set Fz=$$$${x##*_Fz} --t-end $$(SIM_T) \
	  --dt 0.002 --min-frequency 2 --max-order 2 -o $$(@D) -q
$(1)/simulations.csv: $$(foreach f,$$(SIM_FZ),$$(foreach v,$$(SIM_V),$(1)/simulations/V$$(v)_Fz$$(f)/simulate.h5)) gear_plots.py
	$$(PYTHON) gear_plots.py simulations $(1)/simulations $$@
$(1)/stability_map.png: $(1)/hopf-curve.h5 $(1)/slices.csv $(1)/simulations.csv gear_plots.py gear_common.py
	$$(PYTHON) gear_plots.py map $(1) $$@
endef
$(eval $(call MAP_RULES,$(OUT)/map,$(OUT)/model.h5))
$(eval $(call MAP_RULES,$(OUT)/rake15/map,$(OUT)/rake15/model.h5))
map: $(OUT)/map/stability_map.png
# The study's numbers at Fz = 20 kN (Hopf at 5.8 and 75 m/s, within 15 %), the
# simulations' agreement with the map and the dense and sparse paths' agreement (what CI
# checks, on a coarser grid).
check-map: $(OUT)/map/stability_map.png $(OUT)/sparse/continue_special_points.csv
	$(PYTHON) gear_plots.py check $(OUT)/map 20000:5.8,75:0.15
	$(PYTHON) gear_plots.py compare $(OUT)/map/slices/Fz20000/continue_special_points.csv \
	  $(OUT)/sparse/continue_special_points.csv
# The 20 kN slice again with the sparse eigenvalue path (shift-invert, part of the spectrum).
$(OUT)/sparse/continue_special_points.csv: $(OUT)/model.h5 $(ANALYSE)
	mkdir -p $(@D)
	$(ANALYSE) continue --system $< --set V=1 --set Fz=20000 --parameter V --to 80 --eigen sparse -o $(@D) -q
rake15: $(OUT)/rake15/map/stability_map.png

# The simplified gear (models/simple_gear.toml: rigid cylinder, the flexible piston, a
# rigid wheel and the tire) and its stability map in (V, Fz): the Hopf points in V at
# Fz = 20 kN, then their curves for Fz from 4 to 24 kN (Fz / 20 kN from 0.2 to 1.2).
$(OUT)/simple_gear.h5: models/simple_gear.toml $(OUT)/piston.modes.h5 $(SHIMMY_BIN)/shimmy-assemble
	cp $< $(OUT)/simple_gear.toml
	$(SHIMMY_BIN)/shimmy-assemble $(OUT)/simple_gear.toml -o $@
$(OUT)/simple_map/hopf-curve.h5: $(OUT)/simple_gear.h5 $(ANALYSE)
	mkdir -p $(OUT)/simple_map
	$(ANALYSE) hopf-curve --system $< --set V=1 --parameter V --to 80 \
	  --second Fz --second-range 4000:24000 -o $(OUT)/simple_map --plot
simple-map: $(OUT)/simple_map/hopf-curve.h5
