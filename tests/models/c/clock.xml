<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="clock"
  guid="{a7c1d9e2-4b3f-4e8a-b6d0-c10c0c10c0c1}"
  description="Time events every period seconds: a tick count, a phase that alternates low/high and a level (a test FMU)"
  generationTool="phri-cosim tests/fmus/c"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">

  <ModelExchange
    modelIdentifier="clock"
    needsExecutionTool="false"
    completedIntegratorStepNotNeeded="true"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="1"/>
  </UnitDefinitions>

  <TypeDefinitions>
    <SimpleType name="Phase" description="Phase of the clock, toggled at every tick">
      <Enumeration>
        <Item name="low" value="1" description="Before the first tick and after every even tick"/>
        <Item name="high" value="2" description="After every odd tick"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logEvents" description="The ticks"/>
    <Category name="logStatusError" description="Calls that fail (always logged)"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="period" valueReference="0" description="Time between two ticks; the first tick is one period after the start time"
                    causality="parameter" variability="fixed" initial="exact">
      <Real start="0.25" unit="s" min="0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="ticks" valueReference="1" description="Number of time events so far"
                    causality="output" variability="discrete" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="phase" valueReference="2" description="low before the first tick, then toggled at every tick"
                    causality="output" variability="discrete" initial="exact">
      <Enumeration declaredType="Phase" start="1"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="level" valueReference="3" description="The number of ticks as a Real"
                    causality="output" variability="discrete" initial="exact">
      <Real start="0" unit="1"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
    </Outputs>
  </ModelStructure>

</fmiModelDescription>
