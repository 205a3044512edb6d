# The example nose gear's pipeline as a make DAG: `make -C data/nose_gear -j2` reruns only
# stale stages and meshes parts in parallel. Outputs go to $(OUT).
SHIMMY_BIN ?= ../../build/release/stages
OUT ?= out
PARTS := cylinder piston upper_link lower_link

.PHONY: all mesh reduce check clean simple-map
all: reduce
mesh: $(PARTS:%=$(OUT)/%.fe.h5)
reduce: $(PARTS:%=$(OUT)/%.modes.h5)

$(OUT):
	mkdir -p $@

$(OUT)/cylinder.fe.h5: parts/cylinder.toml geometry/cylinder.stl $(SHIMMY_BIN)/shimmy-mesh | $(OUT)
	$(SHIMMY_BIN)/shimmy-mesh $< -o $@
$(OUT)/piston.fe.h5: parts/piston.toml geometry/piston.stl $(SHIMMY_BIN)/shimmy-mesh | $(OUT)
	$(SHIMMY_BIN)/shimmy-mesh $< -o $@
$(OUT)/upper_link.fe.h5: parts/upper_link.toml geometry/torque_link.stl $(SHIMMY_BIN)/shimmy-mesh | $(OUT)
	$(SHIMMY_BIN)/shimmy-mesh $< -o $@
$(OUT)/lower_link.fe.h5: parts/lower_link.toml geometry/torque_link.stl $(SHIMMY_BIN)/shimmy-mesh | $(OUT)
	$(SHIMMY_BIN)/shimmy-mesh $< -o $@

clean:
	rm -rf $(OUT)

# Craig-Bampton with n_k = 0 fixed-interface modes, as the study's reduced model.
NK ?= 0
$(OUT)/%.modes.h5: $(OUT)/%.fe.h5 $(SHIMMY_BIN)/shimmy-reduce
	$(SHIMMY_BIN)/shimmy-reduce $< -o $@ --modes $(NK) --table $(OUT)/$*.frequencies.csv

# Eigenfrequency tables against the committed references (what CI checks).
check: mesh
	for p in $(PARTS); do $(SHIMMY_BIN)/shimmy-reduce $(OUT)/$$p.fe.h5 -o $(OUT)/$$p.check.modes.h5 --no-view \
	  --modes $(NK) --check reference/$$p.frequencies.csv --rtol 1e-6 || exit 1; done

# The simplified gear (models/simple_gear.toml: rigid cylinder, the flexible piston, a
# rigid wheel and the tire) and its stability map in (V, Fz): the Hopf points in V at
# Fz = 20 kN, then their curves for Fz from 4 to 24 kN (Fz / 20 kN from 0.2 to 1.2).
$(OUT)/simple_gear.h5: models/simple_gear.toml $(OUT)/piston.modes.h5 $(SHIMMY_BIN)/shimmy-assemble
	cp $< $(OUT)/simple_gear.toml
	$(SHIMMY_BIN)/shimmy-assemble $(OUT)/simple_gear.toml -o $@
$(OUT)/simple_map/hopf-curve.h5: $(OUT)/simple_gear.h5 $(SHIMMY_BIN)/shimmy-analyse
	mkdir -p $(OUT)/simple_map
	$(SHIMMY_BIN)/shimmy-analyse hopf-curve --system $< --set V=1 --parameter V --to 80 \
	  --second Fz --second-range 4000:24000 -o $(OUT)/simple_map --plot
simple-map: $(OUT)/simple_map/hopf-curve.h5
