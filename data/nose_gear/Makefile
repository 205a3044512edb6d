# The example nose gear's pipeline as a make DAG: `make -C data/nose_gear -j2` reruns only
# stale stages and meshes parts in parallel. Outputs go to $(OUT).
SHIMMY_BIN ?= ../../build/release/stages
OUT ?= out
PARTS := cylinder piston upper_link lower_link

.PHONY: all mesh reduce check clean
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
