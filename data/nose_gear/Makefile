# The example nose gear's pipeline as a make DAG: `make -C data/nose_gear -j2` reruns only
# stale stages and meshes parts in parallel. Outputs go to $(OUT).
SHIMMY_BIN ?= ../../build/release/stages
OUT ?= out
PARTS := cylinder piston upper_link lower_link

.PHONY: all mesh clean
all: mesh
mesh: $(PARTS:%=$(OUT)/%.fe.h5)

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
