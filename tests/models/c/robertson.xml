<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="robertson"
  guid="{2c4e6a8b-0d1f-4e3a-9b5c-7d9f1b3d5e08}"
  description="Robertson's stiff chemical kinetics (a test FMU)"
  generationTool="phri-cosim tests/fmus/c"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">

  <ModelExchange
    modelIdentifier="robertson"
    needsExecutionTool="false"
    completedIntegratorStepNotNeeded="true"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="1"/>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logStatusError" description="Calls that fail (always logged)"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="y1" valueReference="0" description="Concentration of species 1"
                    causality="output" variability="continuous" initial="exact">
      <Real start="1" unit="1"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="y2" valueReference="1" description="Concentration of species 2"
                    causality="output" variability="continuous" initial="exact">
      <Real start="0" unit="1"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="y3" valueReference="2" description="Concentration of species 3"
                    causality="output" variability="continuous" initial="exact">
      <Real start="0" unit="1"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="der(y1)" valueReference="3" description="Rate of y1"
                    causality="local" variability="continuous" initial="calculated">
      <Real derivative="1" unit="1/s"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="der(y2)" valueReference="4" description="Rate of y2"
                    causality="local" variability="continuous" initial="calculated">
      <Real derivative="2" unit="1/s"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="der(y3)" valueReference="5" description="Rate of y3"
                    causality="local" variability="continuous" initial="calculated">
      <Real derivative="3" unit="1/s"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="k1" valueReference="6" description="Rate constant 1"
                    causality="parameter" variability="fixed" initial="exact">
      <Real start="0.04" unit="1/s"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="k2" valueReference="7" description="Rate constant 2"
                    causality="parameter" variability="fixed" initial="exact">
      <Real start="3e7" unit="1/s"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="k3" valueReference="8" description="Rate constant 3"
                    causality="parameter" variability="fixed" initial="exact">
      <Real start="1e4" unit="1/s"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="total" valueReference="9" description="y1 + y2 + y3, conserved"
                    causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="10" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="4" dependencies="1 2 3"/>
      <Unknown index="5" dependencies="1 2 3"/>
      <Unknown index="6" dependencies="2"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="4" dependencies="1 2 3 7 9"/>
      <Unknown index="5" dependencies="1 2 3 7 8 9"/>
      <Unknown index="6" dependencies="2 8"/>
      <Unknown index="10" dependencies="1 2 3"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
